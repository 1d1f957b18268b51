"""Adaptive Communication: probes on six ports, a window, connection types (section 3)."""

from __future__ import annotations

import pytest

from protocol.ac import ACReport, AdaptiveCommunication, Probe
from protocol.automaton import Receive, Start, Tick
from protocol.groundtruth import ConnectionType
from protocol.topology import ALL_PORTS, Port


def test_start_and_every_p_ticks_send_a_probe_on_each_of_the_six_ports() -> None:
    ac = AdaptiveCommunication(period=3, window=4)
    (o,) = ac.step(ac.initial(), Start())
    assert [e.port for e in o.effects] == list(ALL_PORTS)  # type: ignore[union-attr]
    s, sent = o.state, []
    for _ in range(6):
        (o,) = ac.step(s, Tick())
        s = o.state
        sent.append(len(o.effects))
    assert sent == [0, 0, 6, 0, 0, 6]


def test_a_port_is_connected_while_a_probe_arrived_within_the_window() -> None:
    ac = AdaptiveCommunication(period=1, window=2)
    s = ac.step(ac.initial(), Receive(Port.LEFT, Probe(None)))[0].state
    seen = []
    for _ in range(4):
        seen.append(Port.LEFT in ac.connected_ports(s))
        s = ac.step(s, Tick())[0].state
    assert seen == [True, True, True, False]
    assert ac.side_ports(ac.initial()) == frozenset()


@pytest.mark.parametrize(
    ("ports", "kind"),
    [
        ((), ConnectionType.NONE),
        ((Port.FRONT,), ConnectionType.FT),
        ((Port.BACK, Port.UP), ConnectionType.BK),
        ((Port.FRONT, Port.BACK), ConnectionType.FT_BK),
    ],
)
def test_the_connection_type_follows_from_front_and_back(
    ports: tuple[Port, ...], kind: ConnectionType
) -> None:
    ac = AdaptiveCommunication(period=1, window=1)
    s = ac.initial()
    for p in ports:
        s = ac.step(s, Receive(p, Probe(None)))[0].state
    assert ac.connection_type(s) is kind
    assert ac.publish(s) == ACReport(frozenset(ports), kind)


def test_oriented_probes_count_front_only_against_back() -> None:
    ac = AdaptiveCommunication(period=1, window=1, oriented=True)
    (o,) = ac.step(ac.initial(), Start())
    assert {e.msg for e in o.effects} == {Probe(p) for p in ALL_PORTS}  # type: ignore[union-attr]
    s = ac.step(ac.initial(), Receive(Port.FRONT, Probe(Port.FRONT)))[0].state
    s = ac.step(s, Receive(Port.BACK, Probe(Port.FRONT)))[0].state
    assert ac.connection_type(s) is ConnectionType.BK
    assert ac.connected_ports(s) == {Port.FRONT, Port.BACK}
    assert ac.describe(s) == "BK" and repr(Probe(Port.BACK)) == "Probe(B)"


def test_other_messages_are_ignored_and_parameters_are_checked() -> None:
    ac = AdaptiveCommunication(period=1, window=0)
    assert ac.step(ac.initial(), Receive(Port.FRONT, "hello"))[0].state == ac.initial()
    with pytest.raises(ValueError, match="P >= 1"):
        AdaptiveCommunication(period=0, window=1)


# -- hysteresis (confirm = k) ---------------------------------------------------------------------
def _run(ac: AdaptiveCommunication, script: str) -> list[bool]:
    """Feed ``script`` (``r``: a probe arrives on FRONT, ``t``: a tick); FRONT's reading after
    each event."""
    s, seen = ac.initial(), []
    for c in script:
        event = Receive(Port.FRONT, Probe(None)) if c == "r" else Tick()
        s = ac.step(s, event)[0].state
        seen.append(Port.FRONT in ac.connected_ports(s))
        assert 0 <= s.pending[Port.FRONT] < ac.confirm  # a saturating counter, below k
    return seen


def test_without_confirm_every_state_is_the_papers_ac() -> None:
    events = [Start(), Receive(Port.FRONT, Probe(None)), Tick(), Receive(Port.BACK, Probe(None))]
    events += [Tick()] * 4 + [Receive(Port.FRONT, Probe(Port.BACK))]
    plain = AdaptiveCommunication(period=2, window=3)
    one = AdaptiveCommunication(period=2, window=3, confirm=1)
    a = b = plain.initial()
    for event in events:
        (oa,), (ob,) = plain.step(a, event), one.step(b, event)
        a, b = oa.state, ob.state
        assert a == b and oa.effects == ob.effects and a.pending == (0,) * 6
    assert len(a) == 4 and a[:3] == (a.heard, a.phase, a.peer)


def test_with_confirm_k_a_port_reads_connected_at_its_kth_probe_within_the_window() -> None:
    ac = AdaptiveCommunication(period=1, window=2, confirm=3)
    assert _run(ac, "rtrtr") == [False, False, False, False, True]
    # a silence longer than W between two probes starts the streak over
    assert _run(ac, "rtttrtrtr") == [False] * 8 + [True]
    # the miss side does not change: W + 1 silent ticks and a connected port reads missing
    assert _run(ac, "rrr" + "ttt") == [False, False, True, True, True, False]


def test_with_confirm_one_probe_reconnects_and_k_is_checked() -> None:
    assert _run(AdaptiveCommunication(period=1, window=1), "rttr") == [True, True, False, True]
    with pytest.raises(ValueError, match="k >= 1"):
        AdaptiveCommunication(period=1, window=1, confirm=0)
