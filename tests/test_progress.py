"""Progress of long work: a line per tenth where no terminal is (a log, CI), nothing when off."""

import io

from hair.progress import Progress


def test_without_a_terminal_progress_is_a_line_per_tenth_of_the_work():
    out = io.StringIO()
    bar = Progress(200, "runs", label="bench", stream=out)
    for k in range(200):
        bar.update(k + 1, extra="1 failed" if k > 150 else "")
    lines = out.getvalue().splitlines()
    assert len(lines) == 10 and "\r" not in out.getvalue()
    assert lines[0].strip().startswith("bench: 20/200 runs") and "s left" in lines[0]
    assert lines[-1].strip().startswith("bench: 200/200 runs, 1 failed")


def test_progress_that_is_off_writes_nothing():
    out = io.StringIO()
    bar = Progress(10, "reaches", show=False, stream=out)
    for k in range(10):
        bar.update()
    assert out.getvalue() == "" and bar.done == 10
