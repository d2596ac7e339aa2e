"""``python3 -m fenicsx_fluid ...`` starts the ZeroMQ fluid server (same arguments as
``python3 -m fenicsx_fluid.server``)."""

import sys

from .server import main

sys.exit(main())
