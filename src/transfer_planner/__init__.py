"""transfer_planner: plans cradle-hold transfers of a person by a dual-arm nursing-care robot."""

from transfer_planner.errors import InputError, TransferPlannerError

__version__ = "0.1.0"

__all__ = ["InputError", "TransferPlannerError", "__version__"]
