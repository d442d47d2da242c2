"""How often to log a fault that keeps happening: the first nine times, then every 10th up
to 100, every 100th up to 1000 and so on, so that a stream of them is seen at once and
counted without flooding the log."""


def worth_logging(count: int) -> bool:
    """Whether the ``count``-th occurrence (from 1) is one to log."""
    step = 10 ** (len(str(count)) - 1)
    return count % step == 0
