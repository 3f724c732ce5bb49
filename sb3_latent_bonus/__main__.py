"""``python -m sb3_latent_bonus``: the command line."""

import sys

from sb3_latent_bonus.cli import main

sys.exit(main())
