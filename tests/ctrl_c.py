"""Shared by the Ctrl-C tests: run a long call in a child, send it SIGINT, expect KeyboardInterrupt.

Hardened against the environment: the child starts with the default SIGINT handler whatever the
test runner inherited (`nohup`, a CI runner, a shell that ignores SIGINT in background jobs would
otherwise pass SIG_IGN down, and Python installs no KeyboardInterrupt then); the signal is sent
only once the child is inside the call; the child is killed if it outlives the timeout; and the
latency allowed is a loaded machine's, not an idle one's.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

LATENCY = 3.0  # seconds from SIGINT to KeyboardInterrupt; measured ~0.1 s on an idle machine


def _default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def assert_ctrl_c_interrupts(setup: str, call: str) -> None:
    """`setup` imports; `call` is one long-running expression, run in a child process."""
    script = textwrap.dedent(
        f"""
        import signal, sys, threading, time
        signal.signal(signal.SIGINT, signal.default_int_handler)
        {setup}
        def announce():  # "ready" once the main thread has been inside the call for a while
            time.sleep(0.3)
            print("ready", flush=True)
        threading.Thread(target=announce, daemon=True).start()
        try:
            {call}
        except KeyboardInterrupt as error:
            frame = error.__traceback__
            while frame.tb_next is not None:
                frame = frame.tb_next
            print("interrupted in", frame.tb_frame.f_code.co_filename, flush=True)
            sys.exit(0)
        sys.exit(1)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint)  # fmt: skip
    try:
        assert proc.stdout.readline().strip() == "ready"
        sent = time.monotonic()
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
        latency = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, out
    # raised from inside the package's call, not from the script around it
    assert "interrupted in" in out and "passwmr" in out.split("interrupted in", 1)[1], out
    assert latency < LATENCY, latency
