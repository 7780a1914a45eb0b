"""The errors a user can fix: a run, a run folder or a carry that cannot be used as
asked.  Bad values are ValueErrors (FitError, TapTableError, ...); the CLI turns both
into its one-line message."""


class TapcellError(RuntimeError):
    """A DEM run, a run folder or a carry cannot be used as asked; the message says why."""


class ParameterError(ValueError):
    """A bad argument, named in the message: the template has {NAME} for each argument
    it names, so that each caller can spell the names as its user knows them (a
    Python keyword, or a command-line option)."""

    def __init__(self, template: str, *fields: str):
        self.template, self.fields = template, fields
        super().__init__(self.named(str))

    def named(self, spell) -> str:
        """The message with each field spelled by spell(field)."""
        return self.template.format(**{f: spell(f) for f in self.fields})
