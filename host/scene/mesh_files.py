"""polyshade's own readers for OBJ, PLY and OFF mesh files.

Each reader takes the whole file as bytes and returns ``(vertices, faces,
file_normals)``: vertices (V, 3) float64 in file order, faces (F, 3) int64
in file order, every polygon ``(a, b, c, d, ...)`` split into the in-order
fan ``(a, b, c), (a, c, d), ...``, file_normals (V, 3) float64 as stored in
the file (not rescaled) or None when the file stores none. A file the
reader cannot read raises ``MeshFileError`` with one line saying what is
wrong and, for text, on which line; ``meshes.load_mesh`` turns it into an
``InputError``. The readers never show a numpy warning: numbers are
checked before they are cast.

The work is vectorized with numpy: text is cut into tokens by byte masks
and parsed with one ``np.fromstring`` per kind of line; binary PLY elements
whose rows all have the same size are read with one structured dtype. Only
a binary PLY element whose rows differ in size (polygons of mixed sizes)
is walked row by row, to find where each row starts.

OBJ
    ``v`` (x y z; a w or colour columns after them are ignored), ``vn``
    and ``f`` with corners ``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn`` (an
    empty field, as in ``1//``, is an absent one); negative indices count
    back from the last ``v`` (``vn``) above the face; index 0 or one out of
    range is an error naming the line. A face of fewer than 3 corners gives
    no triangle. Every
    other statement (``vt``, ``g``, ``o``, ``s``, ``usemtl``, ``mtllib``,
    ``l``, ...) is skipped, as are ``#`` comments; a backslash at the end of
    a line joins the next line to it. Objects and groups are one mesh, in
    file order. Normals: where every corner has a ``vn``, a position whose
    corners all name the same normal keeps its index and takes that
    normal; a position used with several normals is split, one vertex per
    (position, normal) pair: the pair met first keeps the position's index,
    the others are appended after the file's positions in the order they
    are first met. A position no face uses gets a zero normal. Where some
    corner has no ``vn``, file_normals is None.
PLY
    ``ascii`` (one element row per line; values after a row's last
    property are ignored; float properties are rounded to their declared
    type, as a binary file would hold them), ``binary_little_endian`` and
    ``binary_big_endian``. The ``vertex`` element's x, y, z (any numeric
    type) and, when all three are there, nx, ny, nz; the ``face`` element's
    list ``vertex_indices`` (or ``vertex_index``), and the ``tristrips``
    element's list ``vertex_indices`` with -1 (for an unsigned index type,
    its largest value) ending a strip, as does the end of each row. Strips
    become triangles ``(a, b, c), (c, b, d), (c, d, e), ...`` (odd ones
    swapped so every triangle winds as the first does); triangles that
    repeat an index are dropped. Strip triangles follow the faces. Every
    other element and property is skipped (in binary files by its size). A
    polygon of fewer than 3 vertices gives no triangle.
OFF
    ``OFF``, ``COFF``, ``NOFF`` or ``CNOFF`` (optionally ``ST`` first), the
    counts line (it may follow the keyword on its line, even glued to it as
    in ``OFF8 6 12``), one vertex per line
    (x y z, then for N nx ny nz, then anything), one face per line
    ``n i0 ... i(n-1)`` (colour columns after it ignored); ``#`` comments.
    NOFF normals are file normals. Binary OFF is not read.
"""

from __future__ import annotations

import re
import struct

import numpy as np

Mesh = tuple[np.ndarray, np.ndarray, "np.ndarray | None"]


class MeshFileError(ValueError):
    """A mesh file that cannot be read; the message is one line (no path)."""


# ---------------------------------------------------------------- polygons


def _fans(flat: np.ndarray, starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """(T, 3) in-order fans of the polygons ``flat[starts[p] : starts[p] + lengths[p]]``."""
    starts = np.asarray(starts, dtype=np.int64)
    lengths = np.asarray(lengths, dtype=np.int64)
    n_tri = np.maximum(lengths - 2, 0)
    total = int(n_tri.sum())
    poly = np.repeat(np.arange(len(lengths)), n_tri)
    k = np.arange(total) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri)
    first = starts[poly]
    return np.stack([flat[first], flat[first + k + 1], flat[first + k + 2]], axis=1).reshape(total, 3)


def fan_triangulate(polygons, dtype=np.int64) -> np.ndarray:
    """Split polygons (a (P, n) array or a ragged sequence) into fans, in order.

    Polygon ``(a, b, c, d, ...)`` becomes ``(a, b, c), (a, c, d), ...`` and
    the triangles of polygon p come before those of polygon p + 1. Returns
    (T, 3) vertex indices. (trimesh's own ``triangulate_quads`` groups
    triangles by polygon size, which reorders faces.)
    """
    if isinstance(polygons, np.ndarray) and polygons.ndim == 2:
        p, n = polygons.shape
        if n < 3:
            return np.zeros((0, 3), dtype=dtype)
        k = np.arange(1, n - 1)
        tris = np.stack([np.repeat(polygons[:, :1], n - 2, axis=1), polygons[:, k], polygons[:, k + 1]], axis=2)
        return tris.reshape(p * (n - 2), 3).astype(dtype)
    lengths = np.array([len(p) for p in polygons], dtype=np.int64)
    flat = (np.concatenate([np.asarray(p, dtype=np.int64).reshape(-1) for p in polygons])
            if len(polygons) else np.zeros(0, dtype=np.int64))
    return _fans(flat, np.cumsum(lengths) - lengths, lengths).astype(dtype)


def strip_triangles(flat: np.ndarray, restart: int = -1) -> np.ndarray:
    """(T, 3) triangles of triangle strips in ``flat``, ``restart`` ending a strip.

    Strip ``a b c d e`` gives ``(a, b, c), (c, b, d), (c, d, e)``: the odd
    triangles have their first two corners swapped, so all wind as the first
    does. Triangles with a repeated index (the usual joins between strips)
    are dropped.
    """
    flat = np.asarray(flat, dtype=np.int64).reshape(-1)
    if len(flat) < 3:
        return np.zeros((0, 3), dtype=np.int64)
    breaks = flat == restart
    # position in its strip: distance from the last restart before it
    last = np.maximum.accumulate(np.where(breaks, np.arange(len(flat)), -1))
    j = np.arange(len(flat)) - last - 1
    a, b, c = flat[:-2], flat[1:-1], flat[2:]
    whole = ~(breaks[:-2] | breaks[1:-1] | breaks[2:])
    odd = (j[:-2] % 2) == 1
    tris = np.stack([np.where(odd, b, a), np.where(odd, a, b), c], axis=1)
    keep = whole & (a != b) & (b != c) & (a != c)
    return tris[keep]


# ---------------------------------------------------------------- text

_BINARY = np.zeros(256, dtype=bool)
_BINARY[list(range(0, 9)) + list(range(14, 26)) + list(range(27, 32))] = True  # not 0x1a: a DOS end of file


class _Text:
    """A text cut into whitespace-separated tokens, grouped by line.

    ``clean`` is the text as bytes (uint8) with a newline appended, comments
    (``#`` to the end of the line, when ``comments``) blanked, and a
    backslash before a newline (when ``continuation``) joining two lines
    into one. Rows are the lines that hold tokens: ``row_first`` (index of
    the row's first token), ``row_ntok`` and ``row_end`` (the byte of the
    newline ending the row).
    """

    def __init__(self, data: bytes, start: int = 0, first_line: int = 1, comments=False,
                 continuation=False, kind="text"):
        arr = np.frombuffer(data, dtype=np.uint8)[start:]
        if data.find(b"\n", start) < 0 and data.find(b"\r", start) >= 0:  # old Mac line ends
            arr = np.where(arr == 13, 10, arr).astype(np.uint8)
        control = np.flatnonzero(arr < 32)  # mostly newlines: check just these bytes
        binary = _BINARY[arr[control]]
        if binary.any():
            at = int(control[np.argmax(binary)])
            raise MeshFileError(f"not {kind}: binary data (byte 0x{arr[at]:02x}) at byte {start + at}")
        clean = np.empty(len(arr) + 1, dtype=np.uint8)
        clean[:-1] = arr
        clean[-1] = 10
        if clean[:3].tobytes() == b"\xef\xbb\xbf":  # a UTF-8 byte-order mark
            clean[:3] = 32
        self.first_line = first_line
        self.physical_nl = np.append(control[arr[control] == 10], len(arr))  # bytes of the newlines in clean
        if comments:
            hashes = np.flatnonzero(clean == 35)
            if len(hashes):
                line = np.searchsorted(self.physical_nl, hashes)
                first = np.ones(len(hashes), dtype=bool)
                first[1:] = line[1:] != line[:-1]
                _blank(clean, hashes[first], self.physical_nl[line[first]])
        logical_nl = self.physical_nl
        if continuation:
            back = np.flatnonzero(clean[:-1] == 92)
            if len(back):
                nxt = back + 1
                crlf = (clean[nxt] == 13) & (clean[np.minimum(nxt + 1, len(clean) - 1)] == 10)
                nl = np.where(crlf, nxt + 1, nxt)
                joined = clean[nl] == 10
                clean[back[joined]] = 32
                clean[nl[joined]] = 32
                logical_nl = np.setdiff1d(logical_nl, nl[joined], assume_unique=True)
        self.clean = clean
        # whitespace: every byte <= 32 left (the other control bytes were refused above)
        ws = clean <= 32
        edges = np.flatnonzero(ws[1:] != ws[:-1]) + 1  # token starts and ends, alternating
        if not ws[0]:
            edges = np.append(0, edges)
        self.tok_start, self.tok_end = edges[0::2], edges[1::2]
        tok_line = np.searchsorted(logical_nl, self.tok_start)
        new = np.ones(len(tok_line), dtype=bool)
        new[1:] = tok_line[1:] != tok_line[:-1]
        self.row_first = np.flatnonzero(new)
        self.row_ntok = np.diff(np.append(self.row_first, len(tok_line)))
        self.row_end = logical_nl[tok_line[self.row_first]]
        self.n_rows = len(self.row_first)

    def lineno(self, row: int) -> int:
        """Line number (in the whole file) of a row's first token."""
        pos = self.tok_start[self.row_first[row]]
        return int(np.searchsorted(self.physical_nl, pos)) + self.first_line

    def token(self, t: int) -> bytes:
        return self.clean[self.tok_start[t]:self.tok_end[t]].tobytes()

    def token_text(self, t: int) -> str:
        text = self.token(t).decode("latin-1")
        return repr(text if len(text) <= 40 else text[:40] + "...")

    def numbers(self, rows: np.ndarray, skip: int = 0, dtype=np.float64, slash=False, what="a number"):
        """Values of tokens ``skip`` onwards of ``rows`` (ascending), parsed as ``dtype``.

        Returns the flat values; each row's tokens give one value each
        (with ``slash``, '/' separates values too).
        """
        rows = np.asarray(rows, dtype=np.int64)
        has = self.row_ntok[rows] > skip
        rows = rows[has]
        if len(rows) == 0:
            return np.zeros(0, dtype=dtype)
        if skip:
            # blank the skipped tokens (for OBJ, the keyword), so runs of rows can be cut whole
            skipped = self.row_first[rows][:, None] + np.arange(skip)
            _blank(self.clean, self.tok_start[skipped.reshape(-1)], self.tok_end[skipped.reshape(-1)])
        a = self.tok_start[self.row_first[rows] + skip]
        b = self.row_end[rows] + 1
        cut = np.flatnonzero(np.diff(rows) != 1)  # runs of consecutive rows: one slice each
        run_a, run_b = a[np.append(0, cut + 1)], b[np.append(cut, len(rows) - 1)]
        if len(run_a) <= 4096:
            sub = b"".join(self.clean[i:j].tobytes() for i, j in zip(run_a.tolist(), run_b.tolist()))
        else:
            mask = np.zeros(len(self.clean), dtype=bool)
            _blank(mask, run_a, run_b, value=True)
            sub = self.clean[mask].tobytes()
        if slash:
            sub = sub.replace(b"/", b" ")
        try:
            return np.fromstring(sub, sep=" ", dtype=dtype)
        except ValueError:
            pass
        # find the token at fault (only on the error path, row by row)
        for r in rows.tolist():
            for t in range(self.row_first[r] + skip, self.row_first[r] + self.row_ntok[r]):
                piece = self.token(t).replace(b"/", b" ") if slash else self.token(t)
                try:
                    np.fromstring(piece, sep=" ", dtype=dtype)
                except ValueError:
                    raise MeshFileError(f"line {self.lineno(r)}: {self.token_text(t)} is not {what}") from None
        raise MeshFileError("numbers that cannot be read")  # pragma: no cover - fromstring failed on no token


def _blank(buf: np.ndarray, a: np.ndarray, b: np.ndarray, value=32) -> None:
    """Set ``buf[a[i]:b[i]] = value`` for sorted, disjoint ranges."""
    longest = int((b - a).max()) if len(a) else 0
    if longest <= 8:  # short ranges (keywords): one scatter per byte of the longest
        for k in range(longest):
            buf[a[b - a > k] + k] = value
        return
    if len(a) <= 4096:
        for i, j in zip(a.tolist(), b.tolist()):
            buf[i:j] = value
        return
    d = np.zeros(len(buf) + 1, dtype=np.int8)
    d[a] = 1
    d[b] -= 1
    buf[np.cumsum(d[:-1], dtype=np.int8) > 0] = value


def _as_index(values: np.ndarray, what: str, where) -> np.ndarray:
    """Float values that must be integers -> int64; ``where(i)`` names value i."""
    if values.dtype.kind in "iu":
        return values.astype(np.int64)
    ok = np.isfinite(values) & (np.abs(values) < 2.0**62)
    ints = np.where(ok, values, 0.0).astype(np.int64)
    ok &= ints == values
    if not ok.all():
        i = int(np.argmin(ok))
        raise MeshFileError(f"{where(i)}: {what} {float(values[i])!r} is not an integer")
    return ints


def _check_range(idx: np.ndarray, n_vertices: int, where) -> None:
    bad = (idx < 0) | (idx >= n_vertices)
    if bad.any():
        i = int(np.argmax(bad))
        raise MeshFileError(f"{where(i)}: vertex index {int(idx[i])} is out of range "
                            f"(the file has {n_vertices} vertices)")


# ---------------------------------------------------------------- OBJ

# (slashes, double slashes) in a corner -> (values per corner, column of vn or None)
_OBJ_FORMS = {(0, 0): (1, None), (1, 0): (2, None), (2, 1): (2, 1), (2, 0): (3, 2)}


def read_obj(data: bytes) -> Mesh:
    """Read a Wavefront OBJ file (see the module docstring)."""
    text = _Text(data, comments=True, continuation=True, kind="an OBJ file")
    clean, first = text.clean, text.row_first
    kw_start, kw_len = text.tok_start[first], text.tok_end[first] - text.tok_start[first]
    c0, c1 = clean[kw_start], clean[kw_start + 1]
    high = np.flatnonzero(clean >= 128)
    if len(high):
        t = np.searchsorted(text.tok_start, high, side="right") - 1
        is_kw = np.zeros(len(text.tok_start), dtype=bool)
        is_kw[first] = True
        if is_kw[t].any():
            row = int(np.searchsorted(first, t[np.argmax(is_kw[t])]))
            raise MeshFileError(f"line {text.lineno(row)}: not an OBJ file "
                                f"(a line starts with {text.token_text(first[row])})")
    v_rows = np.flatnonzero((kw_len == 1) & (c0 == ord("v")))
    vn_rows = np.flatnonzero((kw_len == 2) & (c0 == ord("v")) & (c1 == ord("n")))
    f_rows = np.flatnonzero((kw_len == 1) & (c0 == ord("f")))

    def triples(rows, name):
        ntok = text.row_ntok[rows] - 1
        short = ntok < 3
        if short.any():
            r = int(rows[np.argmax(short)])
            raise MeshFileError(f"line {text.lineno(r)}: '{name}' needs 3 numbers")
        values = text.numbers(rows, skip=1)
        offsets = np.cumsum(ntok) - ntok
        return values[offsets[:, None] + np.arange(3)].reshape(-1, 3)

    vertices = triples(v_rows, "v")
    normals = triples(vn_rows, "vn")
    if len(f_rows) == 0:
        return vertices, np.zeros((0, 3), dtype=np.int64), None

    # corners: the tokens after each `f`
    n_corner = text.row_ntok[f_rows] - 1
    corner_start = np.cumsum(n_corner) - n_corner
    corner_face = np.repeat(np.arange(len(f_rows)), n_corner)
    corner_tok = first[f_rows][corner_face] + 1 + (np.arange(int(n_corner.sum())) - corner_start[corner_face])
    slash_at = np.flatnonzero(clean == 47)
    slash_tok = np.searchsorted(text.tok_start, slash_at, side="right") - 1
    n_tok = len(text.tok_start)
    slashes = np.bincount(slash_tok, minlength=n_tok)[corner_tok]
    doubles = np.bincount(slash_tok[clean[slash_at + 1] == 47], minlength=n_tok)[corner_tok]
    form = (int(slashes[0]), int(doubles[0])) if len(corner_tok) else (0, 0)
    v_idx = vn_idx = None
    if form in _OBJ_FORMS and (slashes == form[0]).all() and (doubles == form[1]).all():
        per, vn_col = _OBJ_FORMS[form]
        try:
            values = text.numbers(f_rows, skip=1, dtype=np.int64, slash=True)
        except MeshFileError:
            values = None
        if values is not None and len(values) == per * len(corner_tok):
            values = values.reshape(-1, per)
            v_idx = values[:, 0]
            vn_idx = values[:, vn_col] if vn_col is not None else None
    if v_idx is None:
        v_idx, vn_idx = _obj_corners_slowly(text, f_rows, corner_face, corner_tok)

    def line_of_corner(i):
        return f"line {text.lineno(int(f_rows[corner_face[i]]))}"

    # counts of `v` / `vn` lines above each face, for negative indices
    v_idx = _obj_resolve(v_idx, np.searchsorted(v_rows, f_rows)[corner_face], len(vertices), "v", line_of_corner)
    if vn_idx is not None:
        vn_idx = _obj_resolve(vn_idx, np.searchsorted(vn_rows, f_rows)[corner_face], len(normals), "vn", line_of_corner)

    corner_tris = _fans(np.arange(len(v_idx)), corner_start, n_corner)
    if vn_idx is None:
        return vertices, v_idx[corner_tris], None
    return _obj_split_by_normal(vertices, normals, v_idx, vn_idx, corner_tris)


def _obj_corners_slowly(text: _Text, f_rows, corner_face, corner_tok):
    """Corners of mixed forms: parse each one in Python; errors name the line."""
    v_idx = np.empty(len(corner_tok), dtype=np.int64)
    vn_list = []
    for i, t in enumerate(corner_tok.tolist()):
        token = text.token(t)
        parts = token.split(b"/")
        try:
            if len(parts) > 3 or not parts[0]:
                raise ValueError
            v_idx[i] = int(parts[0])
            if len(parts) > 1 and parts[1]:
                int(parts[1])
            if len(parts) == 3 and parts[2]:  # an empty field ("1//", "1/2/") is an absent one
                vn_list.append(int(parts[2]))
        except (ValueError, OverflowError):
            r = int(f_rows[corner_face[i]])
            raise MeshFileError(f"line {text.lineno(r)}: {text.token_text(t)} is not a face corner "
                                f"(v, v/vt, v//vn or v/vt/vn)") from None
    vn_idx = np.array(vn_list, dtype=np.int64) if len(vn_list) == len(corner_tok) else None
    return v_idx, vn_idx


def _obj_resolve(idx, before, count, name, where):
    """1-based and negative OBJ indices -> 0-based; 0 and out-of-range are errors."""
    zero = idx == 0
    if zero.any():
        raise MeshFileError(f"{where(int(np.argmax(zero)))}: {name} index 0 (OBJ indices start at 1)")
    out = np.where(idx > 0, idx - 1, before + idx)
    bad = (out < 0) | (out >= count)
    if bad.any():
        i = int(np.argmax(bad))
        raise MeshFileError(f"{where(i)}: {name} index {int(idx[i])} is out of range "
                            f"({count} '{name}' lines in the file, {int(before[i])} above this face)")
    return out


def _obj_split_by_normal(vertices, normals, v_idx, vn_idx, corner_tris):
    n_v, n_n = len(vertices), len(normals)
    key = v_idx * n_n + vn_idx
    pairs, first_seen, inverse = np.unique(key, return_index=True, return_inverse=True)
    order = np.argsort(first_seen, kind="stable")  # pairs in the order they are first met
    pos, nrm = pairs[order] // n_n, pairs[order] % n_n
    _, first_of_pos = np.unique(pos, return_index=True)
    primary = np.zeros(len(order), dtype=bool)
    primary[first_of_pos] = True
    new_index = np.where(primary, pos, n_v + np.cumsum(~primary) - 1)
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    corner_vertex = new_index[rank[inverse.reshape(-1)]]
    extra = ~primary
    out_v = np.concatenate([vertices, vertices[pos[extra]]])
    out_n = np.zeros((n_v, 3))
    out_n[pos[primary]] = normals[nrm[primary]]
    out_n = np.concatenate([out_n, normals[nrm[extra]]])
    return out_v, corner_vertex[corner_tris], out_n


# ---------------------------------------------------------------- PLY

_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}
_END_HEADER = re.compile(rb"(?m)^[ \t]*end_header[ \t]*(\r\n|\n|\r|$)")


class _Prop:
    __slots__ = ("name", "count", "value")

    def __init__(self, name, count, value):
        self.name, self.count, self.value = name, count, value  # count None for a scalar


def _ply_header(data: bytes):
    if not (data.startswith(b"ply\n") or data.startswith(b"ply\r\n") or data.startswith(b"ply\r")):
        raise MeshFileError("not a PLY file (it does not start with 'ply')")
    m = _END_HEADER.search(data)
    if m is None:
        raise MeshFileError("the header has no 'end_header' line")
    try:
        header = data[:m.start()].decode("ascii")
    except UnicodeDecodeError:
        raise MeshFileError("the header is not ASCII text") from None
    lines = header.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    fmt, elements = None, []
    for n, line in enumerate(lines[1:], start=2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format":
            if len(words) < 2 or words[1] not in ("ascii", "binary_little_endian", "binary_big_endian"):
                raise MeshFileError(f"line {n}: unknown format {line.strip()!r}")
            fmt = words[1]
        elif words[0] == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise MeshFileError(f"line {n}: expected 'element NAME COUNT', found {line.strip()!r}")
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property":
            if not elements:
                raise MeshFileError(f"line {n}: a property before any element")
            if len(words) == 5 and words[1] == "list":
                if words[2] not in _PLY_TYPES or words[3] not in _PLY_TYPES:
                    raise MeshFileError(f"line {n}: unknown list type in {line.strip()!r}")
                if _PLY_TYPES[words[2]][0] == "f":
                    raise MeshFileError(f"line {n}: a list count must be an integer type")
                elements[-1][2].append(_Prop(words[4], _PLY_TYPES[words[2]], _PLY_TYPES[words[3]]))
            elif len(words) == 3 and words[1] in _PLY_TYPES:
                elements[-1][2].append(_Prop(words[2], None, _PLY_TYPES[words[1]]))
            else:
                raise MeshFileError(f"line {n}: cannot read the property {line.strip()!r}")
        else:
            raise MeshFileError(f"line {n}: unknown header line {line.strip()!r}")
    if fmt is None:
        raise MeshFileError("the header has no 'format' line")
    # every row takes at least one byte: a count past the bytes after the header is refused here,
    # before arrays of that many rows are made (the readers name a smaller shortfall themselves)
    body = len(data) - m.end()
    for name, count, _ in elements:
        if count > body + 1:  # + 1: an ASCII file's last row may end without a newline
            raise MeshFileError(f"element {name} declares {count:,} rows, more than the {body:,} bytes after "
                                f"the header could hold (the file is truncated or its header is wrong)")
    return fmt, elements, m.end(), len(lines) + 1


def _wanted(name: str, props) -> set:
    if name == "vertex":
        return {p.name for p in props if p.name in ("x", "y", "z", "nx", "ny", "nz")}
    if name == "face":
        return {p.name for p in props if p.name in ("vertex_indices", "vertex_index") and p.count}
    if name == "tristrips":
        return {p.name for p in props if p.name == "vertex_indices" and p.count}
    return set()


def read_ply(data: bytes) -> Mesh:
    """Read a PLY file, ascii or binary (see the module docstring)."""
    fmt, elements, body, body_line = _ply_header(data)
    columns = {}  # element name -> {property: scalar values or (flat, starts, lengths)}
    if fmt == "ascii":
        text = _Text(data, start=body, first_line=body_line, kind="an ASCII PLY body")
        values = text.numbers(np.arange(text.n_rows))
        row = 0
        for name, count, props in elements:
            if text.n_rows - row < count:
                raise MeshFileError(f"the header declares {count} '{name}' rows but the file has "
                                    f"only {text.n_rows - row} more lines")
            cols = _ascii_element(text, values, row, count, props, _wanted(name, props), name)
            columns.setdefault(name, cols)
            row += count
        if row < text.n_rows:
            raise MeshFileError(f"line {text.lineno(row)}: more rows than the header declares")
    else:
        endian = "<" if fmt == "binary_little_endian" else ">"
        pos = body
        for name, count, props in elements:
            pos, cols = _binary_element(data, pos, count, props, endian, _wanted(name, props), name)
            columns.setdefault(name, cols)
    return _ply_mesh(columns, elements)


def _ascii_element(text: _Text, values, row0, count, props, wanted, name):
    rows = np.arange(row0, row0 + count)
    cur = text.row_first[rows].copy()
    end = cur + text.row_ntok[rows]
    out = {}

    def short(mask):
        r = int(rows[np.argmax(mask)])
        raise MeshFileError(f"line {text.lineno(r)}: too few values for a '{name}' row")

    for p in props:
        if (cur >= end).any():
            short(cur >= end)
        if p.count is None:
            if p.name in wanted:
                out[p.name] = values[cur]
                if p.value[0] == "f":  # as a binary file would hold it (overflow: inf, reported later)
                    with np.errstate(over="ignore"):
                        out[p.name] = out[p.name].astype(p.value)
            cur = cur + 1
            continue
        lengths = _as_index(values[cur], "the list count", lambda i: f"line {text.lineno(int(rows[i]))}")
        if (lengths < 0).any():
            r = int(rows[np.argmax(lengths < 0)])
            raise MeshFileError(f"line {text.lineno(r)}: a negative list count")
        if (cur + 1 + lengths > end).any():
            short(cur + 1 + lengths > end)
        if p.name in wanted:
            starts = np.cumsum(lengths) - lengths
            owner = np.repeat(np.arange(count), lengths)
            flat = values[np.repeat(cur + 1, lengths) + (np.arange(int(lengths.sum())) - starts[owner])]
            flat = _as_index(flat, "the index", lambda i: f"line {text.lineno(int(rows[owner[i]]))}")
            out[p.name] = (flat, starts, lengths)
        cur = cur + 1 + lengths
    return out  # values after the last property (some writers add them) are ignored


def _binary_element(data: bytes, pos: int, count: int, props, endian, wanted, name):
    """Read (or skip) one binary element at byte ``pos``; returns (end, columns)."""
    size = len(data)

    def truncated(need):
        raise MeshFileError(f"the file ends inside the '{name}' element ({count} rows need at least {need} "
                            f"bytes from byte {pos}, {size - pos} are left): truncated, or the header is wrong")

    dt = lambda t: np.dtype(endian + t)  # noqa: E731
    if count == 0 or not props:
        return pos, {}
    if all(p.count is None for p in props):
        rec = np.dtype({"names": [f"p{i}" for i in range(len(props))],
                        "formats": [dt(p.value) for p in props]})
        if pos + count * rec.itemsize > size:
            truncated(count * rec.itemsize)
        table = np.frombuffer(data, dtype=rec, count=count, offset=pos)
        out = {p.name: table[f"p{i}"] for i, p in enumerate(props) if p.name in wanted}
        return pos + count * rec.itemsize, out

    # guess that every row has the first row's list lengths
    guess, p0 = [], pos
    try:
        for p in props:
            if p.count is None:
                p0 += dt(p.value).itemsize
            else:
                c = int(np.frombuffer(data, dtype=dt(p.count), count=1, offset=p0)[0])
                if c < 0:
                    raise MeshFileError(f"'{name}' row 0: a negative list count")
                guess.append(c)
                p0 += dt(p.count).itemsize + c * dt(p.value).itemsize
    except ValueError as e:
        if isinstance(e, MeshFileError):
            raise
        truncated(p0 - pos + 4)
    names, formats, k = [], [], 0
    for i, p in enumerate(props):
        if p.count is None:
            names.append(f"p{i}")
            formats.append(dt(p.value))
        else:
            names.append(f"c{i}")
            formats.append(dt(p.count))
            names.append(f"p{i}")
            formats.append((dt(p.value), (guess[k],)))
            k += 1
    if pos + count * (p0 - pos) <= size:
        rec = np.dtype({"names": names, "formats": formats})
        table = np.frombuffer(data, dtype=rec, count=count, offset=pos)
        k, same = 0, True
        for i, p in enumerate(props):
            if p.count is not None:
                same &= bool((table[f"c{i}"] == guess[k]).all())
                k += 1
        if same:
            out = {}
            for i, p in enumerate(props):
                if p.name not in wanted:
                    continue
                if p.count is None:
                    out[p.name] = table[f"p{i}"]
                else:
                    block = table[f"p{i}"]
                    n = block.shape[1]
                    out[p.name] = (block.reshape(-1), np.arange(count) * n, np.full(count, n))
            return pos + count * rec.itemsize, out

    # rows of different sizes: walk them to find where each starts
    starts, end = _row_starts(data, pos, count, props, endian, name, truncated)
    arr = np.frombuffer(data, dtype=np.uint8)
    cur = starts
    out = {}

    def gather(byte_pos, t):
        n = t.itemsize
        return arr[byte_pos[:, None] + np.arange(n)].reshape(-1).view(t)

    for p in props:
        if p.count is None:
            t = dt(p.value)
            if p.name in wanted:
                out[p.name] = gather(cur, t)
            cur = cur + t.itemsize
            continue
        ct, vt = dt(p.count), dt(p.value)
        lengths = gather(cur, ct).astype(np.int64)
        if p.name in wanted:
            first = np.cumsum(lengths) - lengths
            owner = np.repeat(np.arange(count), lengths)
            within = np.arange(int(lengths.sum())) - first[owner]
            flat = gather(np.repeat(cur + ct.itemsize, lengths) + within * vt.itemsize, vt)
            out[p.name] = (flat, first, lengths)
        cur = cur + ct.itemsize + lengths * vt.itemsize
    return end, out


def _row_starts(data, pos, count, props, endian, name, truncated):
    """Byte offsets of each row of an element whose rows differ in size (a loop per row)."""
    ops = []  # (bytes before the count, struct of the count, value size), then fixed tail
    fixed = 0
    for p in props:
        if p.count is None:
            fixed += np.dtype(p.value).itemsize
        else:
            ops.append((fixed, struct.Struct(endian + np.dtype(p.count).char), np.dtype(p.value).itemsize))
            fixed = 0
    tail = fixed
    starts = np.empty(count, dtype=np.int64)
    p = pos
    try:
        if len(ops) == 1 and ops[0][1].size == 1:
            (before, st, vsize), = ops
            unsigned = st.format[-1] == "B"
            skip = before + 1
            for i in range(count):
                starts[i] = p
                c = data[p + before]
                if not unsigned and c > 127:
                    raise MeshFileError(f"'{name}' row {i}: a negative list count")
                p += skip + c * vsize + tail
        else:
            for i in range(count):
                starts[i] = p
                for before, st, vsize in ops:
                    c = st.unpack_from(data, p + before)[0]
                    if c < 0:
                        raise MeshFileError(f"'{name}' row {i}: a negative list count")
                    p += before + st.size + c * vsize
                p += tail
    except (IndexError, struct.error):
        truncated(p + 1 - pos)
    if p > len(data):
        truncated(p - pos)
    return starts, p


def _ply_mesh(columns, elements) -> Mesh:
    if "vertex" not in columns:
        raise MeshFileError("no 'vertex' element")
    vert = columns["vertex"]
    n_v = next(count for name, count, _ in elements if name == "vertex")
    missing = [c for c in "xyz" if c not in vert]
    if missing and n_v:
        raise MeshFileError(f"the 'vertex' element has no property {missing[0]}")
    vertices = (np.stack([vert[c].astype(np.float64) for c in "xyz"], axis=1) if n_v
                else np.zeros((0, 3)))
    normals = None
    if n_v and all(c in vert for c in ("nx", "ny", "nz")):
        normals = np.stack([vert[c].astype(np.float64) for c in ("nx", "ny", "nz")], axis=1)

    parts = []
    if "face" in columns:
        face = columns["face"]
        n_f = next(count for name, count, _ in elements if name == "face")
        key = "vertex_indices" if "vertex_indices" in face else "vertex_index"
        if n_f and key not in face:
            raise MeshFileError("the 'face' element has no list 'vertex_indices'")
        if n_f:
            flat, starts, lengths = face[key]
            flat = _ply_indices(flat)
            owner = np.repeat(np.arange(len(lengths)), lengths)
            _check_range(flat, len(vertices), lambda i: f"face {int(owner[i])}")
            parts.append(_fans(flat, starts, lengths))
    if "tristrips" in columns:
        strips = columns["tristrips"]
        n_s = next(count for name, count, _ in elements if name == "tristrips")
        if n_s and "vertex_indices" not in strips:
            raise MeshFileError("the 'tristrips' element has no list 'vertex_indices'")
        if n_s:
            flat, starts, lengths = strips["vertex_indices"]
            restart = -1
            if flat.dtype.kind == "u":
                restart = int(np.iinfo(flat.dtype).max)
            flat = _ply_indices(flat)
            # the end of each row ends its strip too
            with_breaks = np.full(len(flat) + len(lengths), restart, dtype=np.int64)
            owner = np.repeat(np.arange(len(lengths)), lengths)
            with_breaks[np.arange(len(flat)) + owner] = flat
            real = with_breaks != restart
            _check_range(with_breaks[real], len(vertices), lambda i: "tristrips")
            parts.append(strip_triangles(with_breaks, restart))
    faces = np.concatenate(parts) if parts else np.zeros((0, 3), dtype=np.int64)
    return vertices, faces.astype(np.int64).reshape(-1, 3), normals


def _ply_indices(flat: np.ndarray) -> np.ndarray:
    flat = np.asarray(flat)
    if flat.dtype.kind == "f":
        return _as_index(flat.astype(np.float64), "the index", lambda i: f"list value {i}")
    return flat.astype(np.int64)


# ---------------------------------------------------------------- OFF

_OFF_KEYWORD = re.compile(rb"(ST)?(C)?(N)?OFF")


def read_off(data: bytes) -> Mesh:
    """Read an OFF file (see the module docstring)."""
    text = _Text(data, comments=True, kind="an OFF file")
    if text.n_rows == 0:
        raise MeshFileError("empty: not an OFF file")
    keyword = text.token(text.row_first[0])
    m = _OFF_KEYWORD.match(keyword)
    if m is None or not (m.end() == len(keyword) or keyword[m.end():].isdigit()):
        raise MeshFileError(f"not an OFF file (it starts with {text.token_text(text.row_first[0])}, not OFF)")
    has_normals = m.group(3) is not None
    # the counts: on the keyword's line (even glued to it, "OFF8 6 0") or the next
    words = [text.token(t) for t in range(text.row_first[0], text.row_first[0] + text.row_ntok[0])]
    words[0] = keyword[m.end():]
    words = [w for w in words if w]
    count_row = 0
    if not words:
        count_row = 1
        if text.n_rows > 1:
            words = [text.token(t) for t in range(text.row_first[1], text.row_first[1] + text.row_ntok[1])]
    if words and words[0].upper() == b"BINARY":
        raise MeshFileError("binary OFF is not supported")
    if len(words) < 2:
        raise MeshFileError("no counts line (vertices faces edges) after OFF")
    try:
        counts = [int(w) for w in words[:3]]
    except ValueError:
        raise MeshFileError(f"line {text.lineno(count_row)}: the counts line is not integers") from None
    n_v, n_f = counts[0], counts[1]
    if n_v < 0 or n_f < 0:
        raise MeshFileError(f"line {text.lineno(count_row)}: negative counts")
    first_row = count_row + 1
    if text.n_rows - first_row < n_v + n_f:
        raise MeshFileError(f"the counts line declares {n_v} vertices and {n_f} faces but "
                            f"{text.n_rows - first_row} lines follow it")
    if text.n_rows - first_row > n_v + n_f:
        raise MeshFileError(f"line {text.lineno(first_row + n_v + n_f)}: more lines than the counts "
                            f"line declares")
    v_rows = np.arange(first_row, first_row + n_v)
    f_rows = np.arange(first_row + n_v, first_row + n_v + n_f)
    need = 6 if has_normals else 3
    ntok = text.row_ntok[v_rows]
    if (ntok < need).any():
        r = int(v_rows[np.argmax(ntok < need)])
        raise MeshFileError(f"line {text.lineno(r)}: a vertex needs {need} numbers")
    values = text.numbers(v_rows)
    offsets = np.cumsum(ntok) - ntok
    vertices = values[offsets[:, None] + np.arange(3)].reshape(-1, 3)
    normals = values[offsets[:, None] + np.arange(3, 6)].reshape(-1, 3) if has_normals else None
    if n_f == 0:
        return vertices, np.zeros((0, 3), dtype=np.int64), normals

    ntok = text.row_ntok[f_rows]
    values = text.numbers(f_rows)
    offsets = np.cumsum(ntok) - ntok
    lengths = _as_index(values[offsets], "the vertex count", lambda i: f"line {text.lineno(int(f_rows[i]))}")
    bad = (lengths < 0) | (lengths + 1 > ntok)
    if bad.any():
        r = int(f_rows[np.argmax(bad)])
        raise MeshFileError(f"line {text.lineno(r)}: a face 'n i0 ... i(n-1)' needs n indices after n")
    owner = np.repeat(np.arange(n_f), lengths)
    starts = np.cumsum(lengths) - lengths
    flat = values[np.repeat(offsets + 1, lengths) + (np.arange(int(lengths.sum())) - starts[owner])]
    flat = _as_index(flat, "the index", lambda i: f"line {text.lineno(int(f_rows[owner[i]]))}")
    _check_range(flat, n_v, lambda i: f"line {text.lineno(int(f_rows[owner[i]]))}")
    return vertices, _fans(flat, starts, lengths), normals


READERS = {"obj": read_obj, "ply": read_ply, "off": read_off}
