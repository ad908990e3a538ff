import numpy as np

from cosim.buffers import PacketBuffers


def states(v):
    return np.full((4, 1, 1), float(v))


YES = np.array([[True]])


def test_fifo_oldest_first_and_partial_progress():
    b = PacketBuffers((1, 1), capacity=3, packet_bits=100)
    b.enqueue(YES, states(1), t=0)
    b.enqueue(YES, states(2), t=2)
    assert b.backlog_bits[0, 0] == 200
    d = b.transmit(np.array([[60.0]]))
    assert d.count[0, 0] == 0 and b.backlog_bits[0, 0] == 140
    d = b.transmit(np.array([[60.0]]))  # finishes packet 1 (40 bits), 20 into packet 2
    assert d.count[0, 0] == 1 and d.state[0, 0, 0] == 1 and d.sampled_at[0, 0] == 0
    assert b.backlog_bits[0, 0] == 80
    d = b.transmit(np.array([[500.0]]))
    assert d.count[0, 0] == 1 and d.state[0, 0, 0] == 2 and b.backlog_bits[0, 0] == 0
    assert b.delivered[0, 0] == 2 and b.generated[0, 0] == 2


def test_one_transmission_delivers_several_packets_reporting_the_newest():
    b = PacketBuffers((1, 1), capacity=4, packet_bits=100)
    for t in range(3):
        b.enqueue(YES, states(t), t)
    d = b.transmit(np.array([[1000.0]]))
    assert d.count[0, 0] == 3 and d.state[0, 0, 0] == 2 and d.sampled_at[0, 0] == 2


def test_overflow_drops_the_oldest_with_its_partial_progress():
    b = PacketBuffers((1, 1), capacity=2, packet_bits=100)
    b.enqueue(YES, states(1), 0)
    b.transmit(np.array([[30.0]]))  # packet 1 partly sent
    b.enqueue(YES, states(2), 1)
    b.enqueue(YES, states(3), 2)  # full: packet 1 dropped
    assert b.dropped[0, 0] == 1 and b.count[0, 0] == 2
    assert b.backlog_bits[0, 0] == 200  # packet 2 starts from scratch
    d = b.transmit(np.array([[100.0]]))
    assert d.count[0, 0] == 1 and d.state[0, 0, 0] == 2


def test_buffers_are_independent_across_the_batch():
    b = PacketBuffers((2, 2), capacity=2, packet_bits=10)
    due = np.array([[True, False], [False, True]])
    b.enqueue(due, np.arange(16.0).reshape(4, 2, 2), 0)
    d = b.transmit(np.array([[10.0, 10.0], [5.0, 10.0]]))
    assert d.count.tolist() == [[1, 0], [0, 1]]
    assert d.state[1, 0, 0] == 4.0 and d.state[1, 1, 1] == 7.0
