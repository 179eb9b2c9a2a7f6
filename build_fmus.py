#!/usr/bin/env python3
"""Build every FMU into build/fmus/: the checkout's entry to ``seasquirt build``.

The builder is the package module :mod:`seasquirt.build` (so an installed
package can build its FMUs too); this script only runs it. Usage::

    python build_fmus.py              # build what changed
    python build_fmus.py --force      # rebuild all
    python build_fmus.py --check      # build what changed, then validate all with fmpy
    python build_fmus.py --only SeaSquirtPlant
"""

import sys

from seasquirt.build import (SOURCE_DIR, BuildError, build_all, build_one,  # noqa: F401
                             check_all, default_fmu_dir, discover, main)

if __name__ == "__main__":
    sys.exit(main())
