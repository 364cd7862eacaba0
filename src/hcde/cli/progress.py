"""Progress of the long commands on stderr: the steps of their integrations, or their stages.

Every bar goes to stderr (stdout keeps only the command's output, e.g. its ``--json``) and
is shown as :func:`hcde.io.output.progress_shown` says: on a terminal by default, always with
``--progress``, never with ``--no-progress``.
"""

from __future__ import annotations

from contextlib import contextmanager

from hcde.io import output
from hcde.time import stepper


@contextmanager
def time_steps(desc: str):
    """A bar on stderr of the accepted time steps of every integration in the block, with
    the time [s] it has reached. The bar appears with the first integration (a block that
    integrates nothing draws nothing); the block gets a list holding the bar or nothing."""
    holder: list = []
    runs = [0]

    def watch(t0, t, t_end):
        if not holder:
            holder.append(output.progress_bar(None, desc, unit="step"))
        bar = holder[0]
        if t == t0:
            runs[0] += 1
        else:
            bar.update(1)
        more = f", integration {runs[0]}" if runs[0] > 1 else ""
        bar.set_postfix_str(f"t = {t:.3g} s of {t_end:.3g} s{more}", refresh=t == t0)

    try:
        with stepper.watching(watch):
            yield holder
    finally:
        for bar in holder:
            bar.close()


class Stages:
    """A bar of the named stages of a command's work: ``stages.next("rest states")`` says
    that the previous stage is done and names the one that starts."""

    def __init__(self, desc: str, total: int):
        self.desc = desc
        self.bar = output.progress_bar(total, desc, unit="stage")
        self.started = False

    def next(self, stage: str) -> None:
        if self.started:
            self.bar.update(1)
        self.started = True
        self.bar.set_description_str(f"{self.desc}: {stage}")

    def close(self) -> None:
        if self.started:
            self.bar.update(1)
        self.bar.close()


@contextmanager
def stages(desc: str, total: int):
    """:class:`Stages` of ``total`` stages, closed at the end of the block."""
    st = Stages(desc, total)
    try:
        yield st
    finally:
        st.close()
