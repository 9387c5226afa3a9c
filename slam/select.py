"""Which observations a run uses: the paper's variants from the command line.

The paper's Figs. 4 to 6 run the same lobby with some observations left out:
the open path (Fig. 5) without the re-detection of door2 from pose 8, the closed
loop alone (Fig. 4) with door2 only. ``cuik slam`` selects them with

* ``--drop STEP:LANDMARK`` (repeatable): leave out the observation of LANDMARK
  made at step STEP;
* ``--only LANDMARK`` (repeatable): keep the observations of these landmarks only;
* ``--no-closure``: leave out every observation of a landmark whose previous
  kept observation is more than ``--closure-gap K`` steps earlier (default 2).
  A landmark seen again from poses at most K steps apart closes a short, local
  cycle and is kept; one seen again after a longer gap closes a loop of the
  robot's path, and is left out (and so are its later observations, which are
  measured against the last kept one).

The three compose: ``--only`` first, then ``--drop``, then ``--no-closure`` on
what is left. ``--no-closure`` also leaves out the pose-to-pose closures of a
pose graph between poses more than K steps apart (:func:`closure_filter`).
"""

from __future__ import annotations

from typing import Callable, Iterable, Sequence

from .scenario import Scenario

DEFAULT_CLOSURE_GAP = 2


class SelectionError(ValueError):
    """A selection of observations that does not fit the scenario.

    Parameters
    ----------
    message : str
        What is wrong, in one line.
    argument : str
        The keyword argument of :func:`left_out` at fault: ``"drop"``, ``"only"``
        or ``"closure_gap"`` (the command line puts its own flag on the message).

    Examples
    --------
    >>> from slam.simulate import lobby
    >>> try:
    ...     left_out(lobby(1), only=["atlantis"])
    ... except SelectionError as exc:
    ...     print(exc.argument, "-", exc)
    only - no landmark 'atlantis' is observed in the scenario
    """

    def __init__(self, message: str, argument: str):
        super().__init__(message)
        self.argument = argument


def parse_drop(text: str) -> tuple[int, str]:
    """``"8:door2"`` -> ``(8, "door2")``; ``ValueError`` on anything else."""
    step, sep, landmark = text.partition(":")
    if not sep or not landmark.strip():
        raise ValueError(f"expected STEP:LANDMARK, got {text!r}")
    try:
        k = int(step)
    except ValueError:
        raise ValueError(f"expected STEP:LANDMARK with an integer step, got {text!r}") from None
    if k <= 0:
        raise ValueError(f"steps are numbered from 1, got {text!r}")
    return k, landmark.strip()


def left_out(scenario: Scenario, *, drop: Iterable[tuple[int, str]] = (),
             only: Sequence[str] | None = None, no_closure: bool = False,
             closure_gap: int = DEFAULT_CLOSURE_GAP) -> set[tuple[int, str]]:
    """The ``(step, landmark)`` observations of ``scenario`` that a run leaves out.

    Parameters
    ----------
    scenario : Scenario
        The run's scenario.
    drop : iterable of (int, str)
        ``(step, landmark)`` observations to leave out.
    only : sequence of str, optional
        Keep the observations of these landmarks only.
    no_closure : bool
        Leave out the re-observations of a landmark whose previous kept
        observation is more than ``closure_gap`` steps earlier.
    closure_gap : int
        See ``no_closure`` (at least 1).

    Returns
    -------
    set of (int, str)

    Raises
    ------
    SelectionError
        For a ``drop`` that names no observation of the scenario, an ``only``
        landmark it never observes, or a ``closure_gap`` below 1; its
        ``argument`` names the keyword at fault.

    Examples
    --------
    >>> from slam.simulate import lobby
    >>> sorted(left_out(lobby(1), no_closure=True))
    [(8, 'door2')]
    >>> len(left_out(lobby(1), only=["door2"]))
    14
    """
    made = [(k, o.landmark) for k, st in enumerate(scenario.steps, start=1) for o in st.observations]
    names = {lm for _, lm in made}
    out: set[tuple[int, str]] = set()
    if only is not None:
        for lm in only:
            if lm not in names:
                raise SelectionError(f"no landmark {lm!r} is observed in the scenario", "only")
        out |= {(k, lm) for k, lm in made if lm not in set(only)}
    for k, lm in drop:
        if (k, lm) not in made:
            raise SelectionError(f"step {k} has no observation of {lm!r}", "drop")
        out.add((k, lm))
    if no_closure:
        if closure_gap < 1:
            raise SelectionError(f"the closure gap is a positive number of steps, got {closure_gap}",
                                 "closure_gap")
        last: dict[str, int] = {}
        for k, lm in made:
            if (k, lm) in out:
                continue
            if lm in last and k - last[lm] > closure_gap:
                out.add((k, lm))
            else:
                last[lm] = k
    return out


def observation_filter(scenario: Scenario, **options) -> Callable[[int, str], bool] | None:
    """``use(step, landmark)`` for :class:`~slam.online.SlamSession` (None: keep all).

    ``options`` are those of :func:`left_out` (which raises :class:`SelectionError`).
    """
    gone = left_out(scenario, **options)
    if not gone:
        return None
    return lambda k, lm: (k, lm) not in gone


def closure_filter(scenario: Scenario, *, no_closure: bool = False,
                   closure_gap: int = DEFAULT_CLOSURE_GAP) -> Callable[[int, int], bool] | None:
    """``use_closure(step, other)`` for :class:`~slam.online.SlamSession` (None: keep all).

    With ``no_closure``, a closure between the pose of ``step`` and pose
    ``other`` more than ``closure_gap`` steps apart is left out (it closes a
    loop of the path); the closure that hangs a pose without odometry is kept
    by the session whatever this says.

    Examples
    --------
    >>> from slam.scenario import Closure, Step
    >>> sc = Scenario("s", (0.1,) * 3, (0.1,) * 3, [Step(None, None)] + [Step((1.0, 0.0, 0.0), None)] * 4)
    >>> sc.steps[4] = Step((1.0, 0.0, 0.0), None, closures=[Closure(1, (-4.0, 0.0, 0.0), (0.1,) * 3)])
    >>> use = closure_filter(sc, no_closure=True)
    >>> use(5, 1), use(5, 4)
    (False, True)
    """
    if not no_closure:
        return None
    if closure_gap < 1:
        raise SelectionError(f"the closure gap is a positive number of steps, got {closure_gap}", "closure_gap")
    return lambda k, other: k - other <= closure_gap
