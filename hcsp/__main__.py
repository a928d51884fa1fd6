import sys

from hcsp.cli import main

sys.exit(main())
