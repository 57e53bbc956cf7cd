"""The pluggy markers.  A plugin package decorates its hook functions with ``hookimpl``."""

import pluggy

PROJECT = "porescale"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)
