"""``python -m forcedist``. A Ctrl-C while the modules are still being imported ends the
process at once with exit status 130 (:func:`forcedist.interrupt.exit_at_once`)."""

from forcedist.interrupt import exit_at_once

exit_at_once()

from forcedist.cli import entry  # noqa: E402 (after the handler)

entry()
