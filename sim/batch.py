"""Many rides in one MuJoCo model: how a batch model's vectors are the rides' own.

A model of N vehicles (:func:`porpoise.models.build_model_batch`) holds each vehicle's
elements contiguously and in the order of its one-vehicle model. So every component of a
state or control vector (``mjSTATE_QPOS``, ``mjSTATE_CTRL``, ``mjSTATE_MOCAP_POS``, ...) of the
batch is the N vehicles' components one after another, and the sensors likewise; only the
time is shared. :class:`BatchLayout` maps between the two: the rides keep computing their
controls, initial states and series in their one-vehicle layout (the layout that is stored,
resumed from and continued in a sweep), and the batch steps them all in one native call.

The layout is checked when it is built (each component of the batch exactly N times the
vehicle's), so a model that shares an element between vehicles is refused, not misread.
"""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["BatchLayout"]

_TIME = int(mujoco.mjtState.mjSTATE_TIME)


def _bits(spec: int) -> list[int]:
    return [1 << i for i in range(int(spec).bit_length()) if int(spec) >> i & 1]


class BatchLayout:
    """Index maps between a one-vehicle layout and a batch of ``n`` vehicles.

    Parameters
    ----------
    single : mujoco.MjModel
        The one-vehicle model (:func:`porpoise.models.build_model`).
    batch : mujoco.MjModel
        ``n`` vehicles of that structure in one model.
    n : int
    spec : int
        An ``mjtState`` specification (a state or a control spec).

    Attributes
    ----------
    index : (n, width) ndarray of int
        Column of the batch vector holding column j of vehicle i's vector.
    width, batch_width : int
        Size of the one-vehicle and of the batch vector.
    """

    def __init__(self, single: mujoco.MjModel, batch: mujoco.MjModel, n: int, spec: int):
        self.n = int(n)
        self.width = int(mujoco.mj_stateSize(single, spec))
        self.batch_width = int(mujoco.mj_stateSize(batch, spec))
        index = np.empty((self.n, self.width), dtype=np.intp)
        # The components as (single start, size, batch start): the batch holds a component
        # of size s as n blocks of s, vehicle after vehicle (the time: once).
        self._blocks: list[tuple[int, int, int]] = []
        self._time: tuple[int, int] | None = None  # (single, batch) column of the time
        at_single = at_batch = 0
        for bit in _bits(spec):
            size = int(mujoco.mj_stateSize(single, bit))
            size_b = int(mujoco.mj_stateSize(batch, bit))
            if bit == _TIME:
                index[:, at_single] = at_batch
                self._time = (at_single, at_batch)
            else:
                self._blocks.append((at_single, size, at_batch))
                if size_b != self.n * size:
                    raise ValueError(
                        f"batch model: state component {mujoco.mjtState(bit).name} has "
                        f"{size_b} values; allowed: {self.n} vehicles x {size}"
                    )
                offsets = at_batch + size * np.arange(self.n)[:, None] + np.arange(size)
                index[:, at_single : at_single + size] = offsets
            at_single += size
            at_batch += size_b
        self.index = index

    def pack(self, rows, out: np.ndarray | None = None) -> np.ndarray:
        """The batch vector(s) from the vehicles' own: ``rows`` (n, ..., width) ->
        (..., batch_width). The shared time is vehicle 0's."""
        rows = np.asarray(rows)
        if rows.shape[0] != self.n or rows.shape[-1] != self.width:
            raise ValueError(f"rows of shape {rows.shape}; allowed: ({self.n}, ..., {self.width})")
        lead = rows.shape[1:-1]
        if out is None:
            out = np.empty(lead + (self.batch_width,))
        for at_single, size, at_batch in self._blocks:
            if size == 0:
                continue
            # One copy per component, no fancy indexing: the batch's columns of a component
            # seen as (..., n, size) (10.5 -> 6.2 ms for a chunk of 12 Fiala controls,
            # 13850 steps, against a copy per vehicle).
            block = out[..., at_batch : at_batch + self.n * size].reshape(lead + (self.n, size))
            if not np.may_share_memory(block, out):  # reshape copied: out's last axis strided
                raise ValueError("out must be contiguous in its last axis")
            block[...] = np.moveaxis(rows[..., at_single : at_single + size], 0, -2)
        if self._time is not None:  # the shared time is vehicle 0's
            out[..., self._time[1]] = rows[0, ..., self._time[0]]
        return out

    def unpack(self, batch: np.ndarray) -> np.ndarray:
        """The vehicles' own vector(s) from the batch's: (..., batch_width) ->
        (n, ..., width)."""
        batch = np.asarray(batch)
        return np.stack([batch[..., self.index[i]] for i in range(self.n)])

    @classmethod
    def sensors(cls, single: mujoco.MjModel, batch: mujoco.MjModel, n: int) -> np.ndarray:
        """(n, nsensordata) columns of the batch's sensordata holding each vehicle's, checked
        against the one-vehicle model's sensor names."""
        ns = single.nsensordata
        if batch.nsensordata != n * ns or batch.nsensor != n * single.nsensor:
            raise ValueError(
                f"batch model: {batch.nsensordata} sensor values; allowed: {n} vehicles x {ns}"
            )
        for k in range(single.nsensor):
            name = single.sensor(k).name
            for i in (0, n - 1):
                other = batch.sensor(i * single.nsensor + k)
                if not other.name.endswith(name) or other.adr[0] != i * ns + single.sensor_adr[k]:
                    raise ValueError(
                        f"batch model: sensor {other.name!r} at {other.adr[0]} is not vehicle "
                        f"{i}'s {name!r}"
                    )
        return np.arange(n)[:, None] * ns + np.arange(ns)
