"""The viewer reads the .vtp files `solver.output.vtp` writes — including the ~1 in 256 whose raw appended
data ends in a newline byte, which vtk.js 37.3.1 alone truncates (web/js/viewer3d.js guardAppendedEnd)."""
from __future__ import annotations

import base64

import numpy as np


def _vtp_ending_in_newline(tmp_path):
    """A strip of n quads; the last array written (polys offsets) depends on n only, so vary n."""
    from solver.output.vtp import polydata_from_quads, write_vtp
    path = tmp_path / "s.vtp"
    for n in range(1000, 4000):
        x = np.arange(n + 1, dtype=float)
        points = np.concatenate([np.stack([x, 0 * x, 0 * x], 1), np.stack([x, 0 * x, 0 * x + 1], 1)])
        i = np.arange(n)
        quads = np.stack([i, i + 1, n + 2 + i, n + 1 + i], 1)
        vm = (np.arange(n, dtype=np.float32) % 7) * 0.5
        write_vtp(path, polydata_from_quads(points, quads, {"von_mises_MPa": vm, "material_id": np.zeros(n, np.int32)}))
        data = path.read_bytes()
        body = data[:data.rindex(b"</AppendedData>")].rstrip(b" ")
        assert body.endswith(b"\n")
        if body[-2:-1] == b"\n":          # the last data byte is itself a newline
            return data, vm, n
    raise AssertionError("no file with a trailing newline byte")


def test_viewer_reads_a_vtp_whose_data_ends_in_a_newline(page, service, tmp_path):
    data, vm, n = _vtp_ending_in_newline(tmp_path)
    page.goto(f"{service}/case.html")
    result = page.evaluate("""async (b64) => {
        const m = await import('/js/viewer3d.js');
        const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
        let raw = 'ok';
        try { const r = vtk.IO.XML.vtkXMLPolyDataReader.newInstance(); r.parseAsArrayBuffer(bytes.slice().buffer); }
        catch (e) { raw = String(e); }
        const pd = m.parseVtp(bytes.slice().buffer);
        return { raw, polys: pd.getNumberOfPolys(),
                 vm: Array.from(pd.getCellData().getArrayByName('von_mises_MPa').getData()) };
    }""", base64.b64encode(data).decode())
    assert result["polys"] == n
    np.testing.assert_allclose(result["vm"], vm, rtol=1e-6)
    assert result["raw"] != "ok", "vtk.js now reads these files itself; guardAppendedEnd can go"
