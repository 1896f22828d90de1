"""Rigid-body geometry, vectorised over samples.

Units, the quaternion order and sign, and the base frame are stated once, in
the README's "Conventions"; :func:`canonical_quaternions` is their code. What
the arrays add to them:

- A transform ``A2B`` is a 4x4 homogeneous matrix that maps coordinates of a
  point in frame A to coordinates in frame B; equivalently, the pose of A
  expressed in B. ``ee2base`` is the end-effector pose in the base frame.
  Transforms compose right to left: ``a2c = b2c @ a2b``.
- Arrays of transforms have shape ``(n, 4, 4)``, positions ``(n, 3)``,
  quaternions ``(n, 4)``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: Below this length two frames are treated as coincident (a pair frame has no x axis).
DEGENERATE_LENGTH = 1e-4
#: A pair closer than this to vertical is a stack: its frame is set by the base's x, not z.
STACK_ANGLE = np.radians(20.0)


def identity_transforms(n: int) -> FloatArray:
    """``(n, 4, 4)`` identity transforms."""
    return np.tile(np.eye(4), (n, 1, 1))


def as_points(values: npt.ArrayLike, name: str = "positions") -> FloatArray:
    """Return ``values`` as float64 of shape ``(n, 3)``.

    Raises:
        ValueError: If the shape is not ``(n, 3)`` or ``(3,)``.
    """
    array = np.asarray(values, dtype=np.float64)
    if array.ndim == 1:
        array = array[np.newaxis]
    if array.ndim != 2 or array.shape[1] != 3:
        msg = f"{name}: expected shape (n, 3), got {array.shape}"
        raise ValueError(msg)
    return array


def as_quaternions(values: npt.ArrayLike, name: str = "quaternions") -> FloatArray:
    """Return ``values`` as float64 of shape ``(n, 4)`` (x, y, z, w), not normalised.

    Raises:
        ValueError: If the shape is not ``(n, 4)`` or ``(4,)``.
    """
    array = np.asarray(values, dtype=np.float64)
    if array.ndim == 1:
        array = array[np.newaxis]
    if array.ndim != 2 or array.shape[1] != 4:
        msg = f"{name}: expected shape (n, 4) in x y z w order, got {array.shape}"
        raise ValueError(msg)
    return array


def normalize_quaternions(quats: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Normalise quaternions and return them with their original norms.

    Args:
        quats: ``(n, 4)`` quaternions, x y z w.

    Returns:
        ``(unit, norms)``: ``(n, 4)`` unit quaternions in canonical sign and the
        ``(n,)`` norms before normalisation (0 where the input was zero).
    """
    q = as_quaternions(quats)
    norms = np.linalg.norm(q, axis=1)
    safe = np.where(norms > 0.0, norms, 1.0)
    unit = q / safe[:, np.newaxis]
    unit[norms == 0.0] = (0.0, 0.0, 0.0, 1.0)
    return canonical_quaternions(unit), norms


def canonical_quaternions(quats: FloatArray) -> FloatArray:
    """One sign for each rotation: ``w > 0``, or when ``w`` is 0 the first non-zero of x, y, z; no -0.0."""
    order = np.abs(quats[:, [3, 0, 1, 2]]) > 1e-12
    first = np.argmax(order, axis=1)
    leading = quats[np.arange(len(quats)), np.array([3, 0, 1, 2])[first]]
    return np.where(leading[:, np.newaxis] < 0.0, -quats, quats) + 0.0


def rotation_matrices(quats: FloatArray) -> FloatArray:
    """``(n, 3, 3)`` rotation matrices of ``(n, 4)`` quaternions (normalised here)."""
    q = quats / np.linalg.norm(quats, axis=1, keepdims=True)
    x, y, z, w = q.T
    return np.stack(
        [
            np.stack([w * w + x * x - y * y - z * z, 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), w * w - x * x + y * y - z * z, 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), w * w - x * x - y * y + z * z], -1),
        ],
        axis=1,
    )


def matrix_quaternions(matrices: FloatArray) -> FloatArray:
    """``(n, 4)`` unit quaternions of ``(n, 3, 3)`` rotation matrices (determinant > 0).

    A matrix that is not orthogonal (noise in a recorded one) is first replaced
    by the nearest rotation (from its SVD); then the quaternion is computed from
    the largest of the diagonal and the trace (Shepperd's method), which keeps
    it accurate for every angle. Non-finite matrices give NaN.
    """
    m = np.array(matrices, dtype=np.float64, copy=True).reshape(-1, 3, 3)
    finite = np.isfinite(m).all(axis=(1, 2))
    # The largest entry of |m mᵀ - I|, summed entry by entry: numpy's batched matmul of
    # 3x3 matrices takes five times as long.
    worst = np.zeros(len(m))
    for i in range(3):
        for j in range(i, 3):
            dot = m[:, i, 0] * m[:, j, 0] + m[:, i, 1] * m[:, j, 1] + m[:, i, 2] * m[:, j, 2]
            worst = np.maximum(worst, np.abs(dot - (1.0 if i == j else 0.0)))
    off = finite & ~(worst <= 1e-12)
    if off.any():
        u, _, vt = np.linalg.svd(m[off])
        m[off] = u @ vt
    trace = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    choice = np.argmax(np.stack([m[:, 0, 0], m[:, 1, 1], m[:, 2, 2], trace], axis=1), axis=1)
    quats = np.empty((len(m), 4))
    for axis in range(3):
        j, k = (axis + 1) % 3, (axis + 2) % 3
        chosen = choice == axis
        c = m[chosen]
        quats[chosen, axis] = 1.0 - trace[chosen] + 2.0 * c[:, axis, axis]
        quats[chosen, j] = c[:, j, axis] + c[:, axis, j]
        quats[chosen, k] = c[:, k, axis] + c[:, axis, k]
        quats[chosen, 3] = c[:, k, j] - c[:, j, k]
    chosen = choice == 3
    c = m[chosen]
    quats[chosen, 0] = c[:, 2, 1] - c[:, 1, 2]
    quats[chosen, 1] = c[:, 0, 2] - c[:, 2, 0]
    quats[chosen, 2] = c[:, 1, 0] - c[:, 0, 1]
    quats[chosen, 3] = 1.0 + trace[chosen]
    with np.errstate(invalid="ignore"):
        unit: FloatArray = quats / np.linalg.norm(quats, axis=1, keepdims=True)
    return unit


def transforms_from_pq(positions: npt.ArrayLike, quats: npt.ArrayLike) -> FloatArray:
    """Build ``(n, 4, 4)`` transforms from ``(n, 3)`` positions and ``(n, 4)`` unit quaternions."""
    p = as_points(positions)
    q = as_quaternions(quats)
    transforms = np.zeros((len(p), 4, 4))
    transforms[:, :3, :3] = rotation_matrices(q)
    transforms[:, :3, 3] = p
    transforms[:, 3, 3] = 1.0
    return transforms


def pq_from_transforms(transforms: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Split ``(n, 4, 4)`` transforms into ``(n, 3)`` positions and ``(n, 4)`` quaternions (canonical sign)."""
    quats = matrix_quaternions(transforms[:, :3, :3])
    return transforms[:, :3, 3].copy(), canonical_quaternions(quats)


def invert_transforms(a2b: FloatArray) -> FloatArray:
    """Invert rigid transforms: ``(n, 4, 4)`` ``a2b`` to ``b2a``."""
    rotation_t = np.swapaxes(a2b[:, :3, :3], 1, 2)
    b2a = np.zeros_like(a2b)
    b2a[:, :3, :3] = rotation_t
    b2a[:, :3, 3] = -np.einsum("nij,nj->ni", rotation_t, a2b[:, :3, 3])
    b2a[:, 3, 3] = 1.0
    return b2a


def slerp(q0: FloatArray, q1: FloatArray, u: FloatArray) -> FloatArray:
    """Spherical linear interpolation between rows of ``q0`` and ``q1``.

    Args:
        q0: ``(n, 4)`` unit quaternions at ``u = 0``.
        q1: ``(n, 4)`` unit quaternions at ``u = 1``.
        u: ``(n,)`` interpolation parameters in ``[0, 1]``.

    Returns:
        ``(n, 4)`` unit quaternions along the shorter arc.
    """
    dot = np.einsum("ni,ni->n", q0, q1)
    q1 = np.where(dot[:, np.newaxis] < 0.0, -q1, q1)
    dot = np.abs(dot).clip(max=1.0)
    angle = np.arccos(dot)
    sin_angle = np.sin(angle)
    # Nearly identical rotations: linear interpolation is exact to rounding.
    close = sin_angle < 1e-9
    safe = np.where(close, 1.0, sin_angle)
    w0 = np.where(close, 1.0 - u, np.sin((1.0 - u) * angle) / safe)
    w1 = np.where(close, u, np.sin(u * angle) / safe)
    out = w0[:, np.newaxis] * q0 + w1[:, np.newaxis] * q1
    return canonical_quaternions(out / np.linalg.norm(out, axis=1, keepdims=True))


def mean_quaternion(quats: npt.ArrayLike) -> FloatArray:
    """Average rotation of ``(n, 4)`` quaternions (Markley's eigenvector method).

    The method is invariant to the sign of each quaternion, so inputs need no
    alignment. Returns a ``(4,)`` unit quaternion in canonical sign.
    """
    q = as_quaternions(quats)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    _, vectors = np.linalg.eigh(q.T @ q)
    mean: FloatArray = canonical_quaternions(vectors[:, -1][np.newaxis])[0]
    return mean


def mean_quaternions(quats: FloatArray) -> FloatArray:
    """:func:`mean_quaternion` of each row set: ``(k, n, 4)`` quaternions to ``(k, 4)`` means."""
    q = quats / np.linalg.norm(quats, axis=2, keepdims=True)
    _, vectors = np.linalg.eigh(np.einsum("kni,knj->kij", q, q))
    return canonical_quaternions(vectors[:, :, -1])


def geodesic_angles(quats: npt.ArrayLike, reference: npt.ArrayLike) -> FloatArray:
    """Rotation angle in radians between each of ``(n, 4)`` quaternions and ``reference`` ``(4,)``."""
    q = as_quaternions(quats)
    ref = np.asarray(reference, dtype=np.float64)
    dot = np.abs(q @ ref) / (np.linalg.norm(q, axis=1) * np.linalg.norm(ref))
    return np.asarray(2.0 * np.arccos(dot.clip(max=1.0)), dtype=np.float64)


def pair_frames(a_positions: FloatArray, b_positions: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Frames spanned by two frame origins (Appendix A of the LIRA paper).

    The origin is at ``a``; x points towards ``b``; z is as close as possible
    to the base's z axis; ``y = z × x``. When the line from a to b is within
    :data:`STACK_ANGLE` of vertical (stacked objects), the base's z would fix
    the frame's turn about x only through sensor noise, so the base's x takes
    its place (the frame jumps there: a pair exactly at that angle has two).

    Args:
        a_positions: ``(n, 3)`` origins of frame a in the base frame.
        b_positions: ``(n, 3)`` origins of frame b in the base frame.

    Returns:
        ``(pair2base, lengths)``: ``(n, 4, 4)`` transforms and the ``(n,)``
        distances ``|ab|``. Where a length is below ``DEGENERATE_LENGTH`` the
        transform has the base's axes and no meaning; callers check the length.
    """
    ab = b_positions - a_positions
    lengths = np.linalg.norm(ab, axis=1)
    x_axis = ab / np.where(lengths > DEGENERATE_LENGTH, lengths, 1.0)[:, np.newaxis]
    # z is the base's z made perpendicular to x. For a stack (x within
    # STACK_ANGLE of vertical) that residue is mostly sensor noise and would
    # turn the frame at random: the base's x takes the place of the base's z.
    stacked = np.abs(x_axis[:, 2]) > np.cos(STACK_ANGLE)
    reference = np.where(
        stacked[:, np.newaxis], np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    )
    z_axis = reference - np.einsum("ni,ni->n", reference, x_axis)[:, np.newaxis] * x_axis
    z_axis /= np.linalg.norm(z_axis, axis=1, keepdims=True)
    y_axis = np.cross(z_axis, x_axis)
    # Coincident frames span no x axis: give them the base's axes so the result stays a rotation.
    degenerate = lengths <= DEGENERATE_LENGTH
    if degenerate.any():
        x_axis[degenerate], y_axis[degenerate], z_axis[degenerate] = np.eye(3)
    pair2base = np.zeros((len(ab), 4, 4))
    pair2base[:, :3, 0] = x_axis
    pair2base[:, :3, 1] = y_axis
    pair2base[:, :3, 2] = z_axis
    pair2base[:, :3, 3] = a_positions
    pair2base[:, 3, 3] = 1.0
    return pair2base, lengths


def path_deviation(positions: FloatArray, start: FloatArray, goal: FloatArray) -> FloatArray:
    """``(n, d)`` displacement of each position from the nearest point of the segment
    start-goal (in 3D, or in the plane for ``d`` = 2)."""
    line = goal - start
    length2 = float(line @ line)
    if length2 < 1e-12:
        return np.asarray(positions - goal, dtype=np.float64)
    u = np.clip((positions - start) @ line / length2, 0.0, 1.0)
    return np.asarray(positions - (start + u[:, np.newaxis] * line), dtype=np.float64)
