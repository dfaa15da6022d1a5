"""Pieces of a projectile that broke up: the connected parts of its live elements.

Erosion (solver/erosion.py) removes projectile elements that reached the failure strain; where the
eroded elements cut the mesh through, the live elements left form several pieces, each held together
by shared nodes. The heaviest piece is the projectile's *remnant* (its depth, speed and exit are the
headline's); the others are *fragments*, which fly on with the contact and are reported beside it
(a steel core that leaves the block while the jacket stays is an exit of the core).

Pieces are found by label propagation over the element–node graph (each pass gives every element the
smallest label among its nodes and every node the smallest label among its elements), which needs as
many passes as the longest chain of elements in a piece: tens on a bullet mesh, microseconds each.
"""
from __future__ import annotations

import numpy as np


def element_pieces(conn: np.ndarray, elements: np.ndarray) -> np.ndarray:
    """Piece label (0, 1, ...) of each of `elements` (ids into `conn`), elements sharing a node being in
    one piece; labels are numbered in order of each piece's first element."""
    if len(elements) == 0:
        return np.zeros(0, dtype=np.int64)
    local_conn = conn[elements]
    nodes, inverse = np.unique(local_conn, return_inverse=True)
    inverse = inverse.reshape(local_conn.shape)
    node_label = np.arange(len(nodes))
    while True:
        element_label = node_label[inverse].min(axis=1)
        updated = node_label.copy()
        np.minimum.at(updated, inverse, element_label[:, None])
        updated = updated[updated]            # pointer jumping: follow labels to their own label
        if np.array_equal(updated, node_label):
            break
        node_label = updated
    _, labels = np.unique(node_label[inverse].min(axis=1), return_inverse=True)
    return labels.astype(np.int64)


def remnant_and_fragments(conn: np.ndarray, elements: np.ndarray, element_mass: np.ndarray
                          ) -> tuple[np.ndarray, list[np.ndarray]]:
    """(the remnant's element ids, [each fragment's element ids, heaviest first]) of the live
    `elements` with their masses `element_mass`: the remnant is the heaviest piece."""
    labels = element_pieces(conn, elements)
    if len(labels) == 0:
        return elements, []
    piece_mass = np.bincount(labels, weights=element_mass)
    order = np.argsort(-piece_mass, kind="stable")
    pieces = [elements[labels == k] for k in order]
    return pieces[0], pieces[1:]
