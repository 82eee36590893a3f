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
