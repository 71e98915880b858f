"""Signal dispositions for the tests that send a signal to a dragfit child process."""

import signal


def default_signals() -> None:
    """Restore the default SIGINT, SIGHUP and SIGTERM in a child process (``preexec_fn``).

    A test run started in the background (``nohup``, ``cmd &`` without job control) hands its
    children SIGINT and SIGHUP ignored, which exec keeps: the child would never see the signal
    the test sends, and the test would fail for the runner's reason, not dragfit's.
    """
    for signum in (signal.SIGINT, signal.SIGHUP, signal.SIGTERM):
        signal.signal(signum, signal.SIG_DFL)
