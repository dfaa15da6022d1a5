"""Structured hexahedral blocks for the output/analysis tests (VTK_HEXAHEDRON order, SI units)."""
import numpy as np


def block_mesh(x_range, y_range, z_range, shape):
    """Nodes (nn,3) float64 and elements (ne,8) int32 of a box split into shape=(nx,ny,nz) hexes."""
    nx, ny, nz = shape
    axes = [np.linspace(lo, hi, n + 1) for (lo, hi), n in zip((x_range, y_range, z_range), shape)]
    x, y, z = np.meshgrid(*axes, indexing="ij")
    nodes = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    i, j, k = (a.ravel() for a in np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"))

    def node(i, j, k):
        return (i * (ny + 1) + j) * (nz + 1) + k

    elements = np.stack([node(i, j, k), node(i + 1, j, k), node(i + 1, j + 1, k), node(i, j + 1, k),
                         node(i, j, k + 1), node(i + 1, j, k + 1), node(i + 1, j + 1, k + 1),
                         node(i, j + 1, k + 1)], axis=1).astype(np.int32)
    return nodes, elements


def centroids(nodes, elements):
    return nodes[elements].mean(axis=1)
