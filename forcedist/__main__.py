import sys

from forcedist.cli import main

sys.exit(main())
