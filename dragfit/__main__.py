import sys

from dragfit.cli import main

sys.exit(main())
