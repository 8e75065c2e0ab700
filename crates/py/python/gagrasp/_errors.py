"""The exceptions gagrasp raises besides Python's own OSError subclasses (FileNotFoundError,
PermissionError, ...) for files it cannot read or write, and TypeError for arguments of the wrong
type or name."""


class GagraspError(Exception):
    """Base of gagrasp's own exceptions; raised as such for internal faults."""


class InvalidInputError(GagraspError, ValueError):
    """A value, shape or file content gagrasp refuses (a NaN, an (n, 32) grasp array, an empty
    point cloud, an out-of-range option, a corrupt checkpoint); the message names the input."""
