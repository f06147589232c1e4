"""Exceptions raised by lubdyn, each carrying a message a researcher can act on."""

from __future__ import annotations


class LubdynError(Exception):
    """Base class of every error lubdyn raises on purpose.

    Examples
    --------
    >>> from lubdyn.errors import LubdynError, SceneError
    >>> issubclass(SceneError, LubdynError)
    True
    """


class SceneError(LubdynError, ValueError):
    """A scene (file or Python object) is invalid; raised before anything runs.

    ``field`` names the offending entry in dotted form (``"integrator.dt"``).

    Examples
    --------
    >>> from lubdyn.errors import SceneError
    >>> str(SceneError("integrator.dt", "dt must be positive.", "use dt = 1e-3."))
    'integrator.dt: dt must be positive. Fix: use dt = 1e-3.'
    """

    def __init__(self, field: str, message: str, fix: str | None = None):
        self.field = field
        self.fix = fix
        text = f"{field}: {message}"
        if fix:
            text += f" Fix: {fix}"
        super().__init__(text)


class RegistryError(LubdynError, KeyError):
    """An unknown or duplicate component name.

    Examples
    --------
    >>> import lubdyn
    >>> try:
    ...     lubdyn.integrators.get("velocity_verlett")
    ... except lubdyn.RegistryError as exc:
    ...     print(str(exc).split(".")[0])
    unknown integrator 'velocity_verlett'
    """

    def __str__(self) -> str:  # KeyError quotes its message; we do not want that
        return str(self.args[0]) if self.args else ""


class InstabilityError(LubdynError, RuntimeError):
    """The integration became unstable (overlap, NaN or runaway velocity).

    Attributes give the step, time, particles and gap involved so that the caller
    can report them and keep the last good state: ``step``, ``time`` [time],
    ``particles`` (indices), ``gap`` [length] or None, ``remedy`` (what to change).

    Examples
    --------
    >>> from lubdyn.errors import InstabilityError
    >>> err = InstabilityError("particle overlap", 120, 1.2, (3, 7), -1e-4, "Reduce dt.")
    >>> str(err)
    'particle overlap at step 120 (t = 1.2); particles 3, 7; gap -1.000e-04. Reduce dt.'
    """

    def __init__(self, reason: str, step: int, time: float, particles=(), gap=None,
                 remedy: str = ""):
        self.reason = reason
        self.step = int(step)
        self.time = float(time)
        self.particles = tuple(int(p) for p in particles)
        self.gap = None if gap is None else float(gap)
        self.remedy = remedy
        parts = [f"{reason} at step {self.step} (t = {self.time:.6g})"]
        if self.particles:
            parts.append("particles " + ", ".join(map(str, self.particles)))
        if self.gap is not None:
            parts.append(f"gap {self.gap:.3e}")
        msg = "; ".join(parts) + "."
        if remedy:
            msg += " " + remedy
        super().__init__(msg)


# ---------------------------------------------------------------------------- exit codes
#
# The exit codes of the ``lubdyn`` command, in one place (documented in
# docs/robustness.md and in ``lubdyn run --help``).

EXIT_OK = 0            #: the run (or command) completed and every output was written
EXIT_FAILURE = 1       #: an internal error (a bug): please report it
EXIT_SCENE = 2         #: invalid scene, scene file or command line; nothing was run
EXIT_UNSTABLE = 3      #: the run became unstable (the last good state is kept)
EXIT_OUTPUT = 4        #: outputs could not be written (disk full, read-only, permissions)
EXIT_REFUSED = 5       #: refused to start: the folder holds a run, or the scene is too big
EXIT_SIGNAL_BASE = 128  #: stopped by signal N: exit 128 + N (the shell's convention)
EXIT_INTERRUPTED = 130  #: Ctrl-C (SIGINT = 2)
EXIT_HANGUP = 129       #: SIGHUP (1): the terminal went away
EXIT_TERMINATED = 143   #: SIGTERM (15): kill, timeout, SLURM pre-emption, docker stop
EXIT_BROKEN_PIPE = 141  #: the reader of standard output went away (SIGPIPE = 13)

LubdynError.exit_code = EXIT_SCENE
InstabilityError.exit_code = EXIT_UNSTABLE


def signal_exit_code(signum: int | None) -> int:
    """Exit code of a run stopped by signal ``signum`` (130 when unknown)."""
    return EXIT_SIGNAL_BASE + int(signum) if signum else EXIT_INTERRUPTED


class OutputError(LubdynError):
    """An output (or input) file could not be written or read because of the system:
    disk full, read-only file system, permission denied, a path through a file.

    Built from the :class:`OSError` with ``OutputError.from_os_error``; ``what`` names the
    output (``"checkpoint"``, ``"samples"``, ...), ``path`` the file and ``errno`` the
    system error number. ``str()`` is one paragraph saying what happened and what to do.

    Examples
    --------
    >>> import errno
    >>> from lubdyn.errors import OutputError
    >>> err = OutputError.from_os_error(OSError(errno.ENOSPC, "No space left on device"),
    ...                                 "runs/a/checkpoint.npz", "checkpoint")
    >>> err.exit_code, str(err).split(":")[0]
    (4, 'cannot write the checkpoint runs/a/checkpoint.npz')
    """

    exit_code = EXIT_OUTPUT

    def __init__(self, message: str, path=None, errno_: int | None = None,
                 what: str | None = None):
        self.path = None if path is None else str(path)
        self.what = what
        self.errno = errno_
        super().__init__(message)

    @classmethod
    def from_os_error(cls, exc: OSError, path=None, what: str | None = None) -> OutputError:
        """The OutputError for ``exc`` on ``path`` (``exc.filename`` by default);
        an OutputError is returned unchanged.

        Examples
        --------
        >>> import errno
        >>> err = OutputError.from_os_error(OSError(errno.ENOSPC, "No space left"),
        ...                                 "run/out.csv", "samples")
        >>> err.errno == errno.ENOSPC, err.path
        (True, 'run/out.csv')
        """
        if isinstance(exc, OutputError):
            return exc
        path = path if path is not None else (exc.filename or None)
        return cls(describe_os_error(exc, path, what), path, exc.errno, what)


def describe_os_error(exc: OSError, path=None, what: str | None = None) -> str:
    """One sentence (or two) for a system error on ``path``: the cause in plain words
    and the remedy."""
    import errno as E

    code = exc.errno
    where = f" {path}" if path else ""
    subject = f"cannot write the {what}{where}" if what else f"cannot use{where}"
    causes = {
        E.ENOSPC: ("the disk is full", "Free some space (or use --out on another disk)"),
        E.EDQUOT: ("the disk quota is exceeded", "Free some space within your quota"),
        E.EROFS: ("the file system is read-only", "Choose a writable folder with --out"),
        E.EACCES: ("permission denied", "Choose a folder you can write to (--out) or fix "
                   "its permissions"),
        E.EPERM: ("the operation is not permitted", "Choose a folder you can write to "
                  "(--out) or fix its permissions"),
        E.ENOTDIR: ("a part of that path is a file, not a folder", "Choose another --out, "
                    "or move the file away"),
        E.EISDIR: ("it is a folder, not a file", "Give a file name"),
        E.EEXIST: ("a file of that name exists where a folder is needed", "Choose another "
                   "--out, or move the file away"),
        E.ENAMETOOLONG: ("the file name is too long", "Use a shorter path"),
        E.EIO: ("an input/output error (a failing disk or network file system)",
                "Check the disk"),
        E.EMFILE: ("too many files are open", "Raise the limit (ulimit -n)"),
        E.EFBIG: ("the file is larger than allowed (ulimit -f or the file system's limit)",
                  "Raise the limit or write to another disk"),
    }
    if code in causes:
        cause, fix = causes[code]
    else:
        cause, fix = (exc.strerror or str(exc) or type(exc).__name__), "Check the path"
    return f"{subject}: {cause}. {fix}."


class RunExistsError(LubdynError):
    """The output folder already holds a run (finished or not) and neither resume nor
    overwrite was asked for (``lubdyn run`` exits 5; ``--resume`` continues the run,
    ``--force`` replaces it).

    Examples
    --------
    >>> from lubdyn.errors import RunExistsError
    >>> RunExistsError("runs/a holds a run").exit_code
    5
    """

    exit_code = EXIT_REFUSED


class TooLargeError(LubdynError):
    """The scene would not fit in this machine's memory (the message gives the
    estimate in bytes; ``lubdyn run`` exits 5 before allocating anything).

    Examples
    --------
    >>> from lubdyn.errors import TooLargeError
    >>> TooLargeError("the scene would not fit in this machine's memory").exit_code
    5
    """

    exit_code = EXIT_REFUSED


class Interrupted(KeyboardInterrupt):
    """A stop signal (SIGINT, SIGTERM, SIGHUP) that arrived while lubdyn could not stop
    at a step boundary (a second signal). ``signum`` is the signal's number; the
    command exits ``128 + signum``.

    Examples
    --------
    >>> import signal
    >>> from lubdyn.errors import Interrupted, signal_exit_code
    >>> exc = Interrupted(signal.SIGTERM)
    >>> exc.signum, signal_exit_code(exc.signum)
    (15, 143)
    """

    def __init__(self, signum: int):
        self.signum = int(signum)
        super().__init__(signum)
