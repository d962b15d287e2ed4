"""``python -m training.cli``: the ``image2mesh`` console script."""
import sys

from training.cli import main

sys.exit(main())
