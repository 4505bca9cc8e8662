import sys

from quadgsl.cli import main

sys.exit(main())
