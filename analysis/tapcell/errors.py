"""The errors a user can fix: a run, a run folder or a carry that cannot be used as
asked.  Bad values are ValueErrors (FitError, TapTableError, ...); the CLI turns both
into its one-line message."""


class TapcellError(RuntimeError):
    """A DEM run, a run folder or a carry cannot be used as asked; the message says why."""
