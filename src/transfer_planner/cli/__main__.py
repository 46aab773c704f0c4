import sys

from transfer_planner.cli import main

sys.exit(main())
