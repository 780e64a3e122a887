"""The gait measures of the stairs diagnosis (evaluation/gait.py) on hand-made tracks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sparsevis.evaluation.gait import edge_crossings, stair_edges, swings


def test_the_paper_stairs_edges_and_tops():
    x, z = stair_edges(1.5, 0.15, 0.30, 4)
    assert x == pytest.approx([1.5, 1.8, 2.1, 2.4])
    assert z == pytest.approx([0.15, 0.30, 0.45, 0.60])  # riser k rises to k * riser


def test_swings_run_from_the_last_contact_to_the_next_touchdown():
    contact = np.array([0, 0, 1, 1, 0, 0, 0, 1, 1, 0, 0], bool)  # starts in the air: not a swing
    assert [(s.liftoff, s.touchdown) for s in swings(contact)] == [(3, 7), (8, None)]


def test_a_foot_that_swings_over_the_edge_clears_it_and_one_that_drags_stubs():
    radius = 0.03
    # lifts off at x = 1.3 from the floor (centre z = radius), arcs 0.2 m up, lands on tread 1
    x = np.linspace(1.3, 1.7, 9)
    z = radius + np.array([0.0, 0.05, 0.12, 0.18, 0.20, 0.19, 0.17, 0.15, 0.15])
    contact = np.array([1, 0, 0, 0, 0, 0, 0, 0, 1], bool)
    (c,) = edge_crossings(x, z, contact, np.array([1.5]), np.array([0.15]), radius)
    assert c.edge == 1 and c.step == 4  # x = 1.5 at step 4
    assert c.clearance == pytest.approx(0.20 - 0.15)
    assert c.liftoff_distance == pytest.approx(0.2)
    assert c.swing_height == pytest.approx(0.20)
    assert c.step_length == pytest.approx(0.4)
    low = radius + np.full(9, 0.08)  # a foot 8 cm up when it reaches a 15 cm riser: its face
    (stub,) = edge_crossings(x, low, np.zeros(9, bool), np.array([1.5]), np.array([0.15]), radius)
    assert stub.clearance == pytest.approx(-0.07)
    assert math.isnan(stub.liftoff_distance)  # never on the terrain before: no swing


def test_edges_the_foot_never_reaches_are_not_reported():
    x = np.linspace(1.0, 1.6, 7)
    crossings = edge_crossings(x, np.full(7, 0.3), np.zeros(7, bool), np.array([1.5, 1.8]), np.array([0.1, 0.2]), 0.03)
    assert [c.edge for c in crossings] == [1]
