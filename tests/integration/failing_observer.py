"""Observers that fail on purpose, importable by the observers' process (``offload``) of a
test: a test puts this directory on PYTHONPATH."""

from contact_coupler.recording import ObserverError


class FailsAtStep:
    def __init__(self, k: int) -> None:
        self.k = k

    def wants_geometry(self, k: int) -> bool:
        return False

    def begin(self, scenario, line) -> None:
        pass

    def step(self, sample, nodes) -> None:
        if sample.k == self.k:
            raise RuntimeError(f"observer bug at step {self.k}")

    def end(self, result) -> None:
        pass


class FailsToBegin(FailsAtStep):
    def __init__(self) -> None:
        super().__init__(-1)

    def begin(self, scenario, line) -> None:
        raise ObserverError("--rerun spawn: no viewer here (on purpose)")


class SlowToClose(FailsAtStep):
    """Takes ``seconds`` to close, then writes ``marker``: whoever waits for it sees the file."""

    def __init__(self, marker, seconds: float) -> None:
        super().__init__(-1)
        self.marker, self.seconds = marker, seconds

    def end(self, result) -> None:
        import time
        time.sleep(self.seconds)
        self.marker.write_text(str(result.run["steps"]))
