"""plant.torque_delay's DelayedExchange around a stand-in exchange: torques n - d applied,
diagnostics undelayed, the truths and the ``during`` hook passed through, attributes too.

The stand-in (:class:`RecordingExchange`) takes the place of plant.loop's exchange (in
process or over Zenoh): it returns a torque tagged with the step and records what it was
handed. The mutation run of plant/torque_delay.py (docs/mutation.md, "The torque delay") found
these paths unseen by the in-process runs.
"""

from __future__ import annotations

import pytest

from plant.torque_delay import DelayedExchange, TorqueDelay, takes_during, with_torque_delay


class RecordingExchange:
    """Stands in for the plant's exchange: reply k for robot r is ("tau", r, k)."""

    def __init__(self, diag=None):
        self.calls, self.events, self.diag, self.some_attr = [], [], diag, "passed through"

    def __call__(self, states, truths, during=None):
        self.calls.append((states, truths))
        if during is not None:
            self.events.append("during inside")
            during()
        return {r: (("tau", r, k), self.diag) for r, k in states.items()}


class TwoArgExchange(RecordingExchange):
    def __call__(self, states, truths):  # no during hook: the wrapper calls it after
        self.events.append("exchanged")
        return super().__call__(states, truths)


def run(ex, steps=5, during=True):
    wrapped, events = DelayedExchange(ex, 2), ex.events
    out = []
    for k in range(steps):
        hook = (lambda: events.append("during")) if during else None
        out.append(wrapped({"a": k, "b": k}, {"truth": k}, hook))
    return wrapped, out


def test_the_torque_of_step_n_is_applied_at_n_plus_d_and_the_diagnostics_are_not_delayed():
    ex = RecordingExchange()
    _, out = run(ex)
    assert [o["a"][0][2] for o in out] == [0, 0, 0, 1, 2]  # the first torque held for d steps
    assert [o["b"][1] for o in out] == [("tau", "b", k) for k in range(5)]  # diag: undelayed reply
    assert [truths for _, truths in ex.calls] == [{"truth": k} for k in range(5)]


def test_a_given_diagnostic_is_kept():
    _, out = run(RecordingExchange(diag="diag"))
    assert all(o[r][1] == "diag" for o in out for r in "ab")


def test_the_during_hook_runs_once_a_step_inside_the_exchange_or_after_it():
    ex = RecordingExchange()
    run(ex, steps=2)
    assert ex.events == ["during inside", "during"] * 2
    two = TwoArgExchange()
    run(two, steps=2)
    assert two.events == ["exchanged", "during"] * 2
    assert [truths for _, truths in two.calls] == [{"truth": 0}, {"truth": 1}]
    quiet = RecordingExchange()
    run(quiet, steps=2, during=False)
    assert quiet.events == [] and [truths for _, truths in quiet.calls] == [{"truth": 0}, {"truth": 1}]


def test_attributes_pass_through_and_d_0_is_the_plain_exchange():
    ex = RecordingExchange()
    assert DelayedExchange(ex, 1).some_attr == "passed through"
    assert with_torque_delay(ex, 0) is ex
    assert isinstance(with_torque_delay(ex, 1), DelayedExchange)


def test_takes_during_reads_the_signature():
    assert takes_during(RecordingExchange()) and not takes_during(TwoArgExchange())
    assert not takes_during(len)  # a builtin without a third parameter
    assert not takes_during(max)  # no signature to read (ValueError): not assumed to take it


def test_a_negative_or_fractional_delay_is_one_sentence():
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match=r"whole number of periods >= 0, not "):
            TorqueDelay(bad)  # type: ignore[arg-type]
