"""Error types. Every error a user can cause derives from `DemolError`; the CLI prints
its one-line message and exits non-zero instead of showing a traceback."""

__all__ = [
    "DemolError",
    "SpecError",
    "ScheduleFileError",
    "PluginError",
    "LegalisationError",
    "PipelineError",
    "DemolWarning",
]


class DemolError(Exception):
    """Base class of errors caused by user input (specs, files, plugins, options)."""


class SpecError(DemolError):
    """A device spec or instruction is malformed or physically impossible."""


class ScheduleFileError(DemolError):
    """A schedule file is missing, truncated, corrupt or of an unknown version."""


class PluginError(DemolError):
    """A plugin is missing, broken, conflicting or raised while running."""


class LegalisationError(DemolError):
    """A waveform cannot be made legal for its line (clipping, band, granularity)."""


class PipelineError(DemolError):
    """The pass pipeline configuration is inconsistent."""


class DemolWarning(UserWarning):
    """Something the compiler ignored or limited on the user's behalf (the CLI prints
    `demol: warning: ...`)."""
