"""Data generation: the reference recruitment model and the surrogate's training data set.

* ``recruitment`` — reference musculoskeletal recruitment model (stands in for AnyBody) and its
  ``ReferenceRecruitment`` hip-moment closure;
* ``sampling`` — virtual people and per-person samples of posture, contacts and friction;
* ``dataset`` — Parquet data set with schema, manifest and the two 8:1:1 splits.
"""
