import sys

from porescale.cli import main

sys.exit(main())
