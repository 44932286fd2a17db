"""Errors the command line turns into one-line messages with exit code 2 (bad input) or 1."""


class ConfigError(ValueError):
    """A bad input value; the message names the key and the allowed range."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread: a KeyboardInterrupt (every clean-up that Ctrl-C runs
    runs for it too), told apart for the exit code, 143 = 128 + SIGTERM."""


def raise_terminated(signum, frame):
    """Signal handler: SIGTERM as the exception Terminated."""
    raise Terminated


class SimulationFailed(RuntimeError):
    """A run that diverged or failed; `partial` holds what was computed until then."""

    def __init__(self, message, partial=None):
        super().__init__(message)
        self.partial = partial


class ImpactStepWarning(UserWarning):
    """A run whose teeth separated or struck the back flanks at a step coarser than tooth
    impacts need (gearbox_mbs.simulation.impact_step_check); the command line prints it."""


class AliasWarning(UserWarning):
    """A run whose stored states are sampled too slowly for some of its modes: their content
    folds into the output band, where the decimation filter cannot remove it
    (gearbox_mbs.simulation.folded_modes); the command line prints it."""
