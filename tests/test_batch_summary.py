"""``summary.csv``: the constraint failing most often, the one binding at the best row, and best rows
on a grid edge or outside the surrogate's training domain — each re-derived here from the Parquet
rows and the scenario's own fields (not from the summary's code)."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from test_batch import _table  # noqa: E402

import transfer_planner.batch.figures as figures_mod  # noqa: E402
from transfer_planner.batch import describe, parse_grid, run_batch, virtual_population  # noqa: E402
from transfer_planner.batch.evaluate import CONSTRAINTS, flag_column  # noqa: E402
from transfer_planner.case import prepare_case  # noqa: E402
from transfer_planner.scenario import Scenario  # noqa: E402


def _rows(path: Path) -> list[dict]:
    with (path / "summary.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


def _relative_margins(s: Scenario, row) -> dict[str, float]:
    """Margin over limit of each named constraint at one Parquet row, from the scenario's fields."""
    lim, fr = s.limits, s.friction
    f = 1.0 - fr.safety_margin
    return {
        "contact/back/pressure": (lim.pressure_kPa.back - row["peak_back_kPa"]) / lim.pressure_kPa.back,
        "contact/back/friction": (f - row["friction_util_back"]) / f,
        "contact/back/N_min": (row["N_back_N"] - lim.N_min_N) / lim.N_min_N,
        "contact/thigh/pressure": (lim.pressure_kPa.thigh - row["peak_thigh_kPa"]) / lim.pressure_kPa.thigh,
        "contact/thigh/friction": (f - row["friction_util_thigh"]) / f,
        "contact/thigh/N_min": (row["N_thigh_N"] - lim.N_min_N) / lim.N_min_N,
        "human/hip/strength": (lim.strength_fraction - row["hip_strength_util"]) / lim.strength_fraction,
    }


@pytest.mark.parametrize("grid, edge, outside", [
    # the README's example, coarser: its optimum lies on three grid ends and below the trained d_thigh
    (["d_b=0.1:0.5:9", "d_t=0.05:0.35:9", "hip=60:120:4"], {"hip_min", "d_b_max", "d_t_min"}, {"d_thigh_m"}),
    # inside the trained domain (d_back 0.146-0.654 m, d_thigh 0.089-0.472 m) and no edge in hip
    (["d_b=0.2:0.4:9", "d_t=0.12:0.3:9", "hip=60:120:4"], None, set()),
])
def test_summary_names_both_constraints_and_flags_edge_and_domain(tmp_path, monkeypatch, grid, edge, outside):
    s = Scenario.from_mapping({"robot": None})
    pop = virtual_population(2, seed=5)
    d = describe(s, parse_grid(grid), pop, block_size=64, chunk_size=128)
    seen = {}
    real = figures_mod.population_figure
    monkeypatch.setattr(figures_mod, "population_figure", lambda *a, **kw: (seen.update(kw), real(*a, **kw))[1])
    out = tmp_path / "run"
    run_batch(d, out, progress=False, figures=True)
    t = _table(out).to_pydict()
    cols = {k: np.asarray(v) for k, v in t.items()}
    weights_domain = prepare_case(s).closure.weights.domain
    at_edge = []
    for p, row in enumerate(_rows(out)):
        assert "binding_constraint" not in row  # the old ambiguous name is gone
        mine = cols["patient"] == p
        fails = {c: int((~cols[flag_column(c)][mine]).sum()) for c in CONSTRAINTS}
        top = max(fails.values())
        assert row["most_often_failing_constraint"] == (max(CONSTRAINTS, key=lambda c: fails[c]) if top else "")
        best = int(row["best_row"])
        assert best >= 0 and cols["feasible"][best]
        at_best = {k: float(v[best]) for k, v in cols.items() if v.dtype.kind == "f"}
        rel = _relative_margins(s, at_best)
        name = min(rel, key=rel.get)
        assert row["binding_constraint_at_best"] == name
        # float32 columns, printed to 6 significant digits: 1e-5 relative
        assert float(row["binding_relative_margin_at_best"]) == pytest.approx(rel[name], rel=1e-5, abs=1e-6)
        edges = set(filter(None, row["best_at_grid_edge"].split(";")))
        if edge is not None:
            assert edges == edge
        at_edge.append(bool(edges))
        expected_out = set()
        for feature, column in (("d_back_m", "d_back_m"), ("d_thigh_m", "d_thigh_m")):
            lo, hi = weights_domain[feature]
            if not lo - 1e-5 <= at_best[column] <= hi + 1e-5:
                expected_out.add(feature)
        assert expected_out == outside  # the grids above vary only the contacts outside the domain
        assert set(filter(None, row["best_outside_training_domain"].split(";"))) == outside
    assert list(seen["at_edge"]) == at_edge
    assert (out / "figures" / "population.png").is_file()
