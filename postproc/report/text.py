"""The summary lines on stderr, from the JSON report (a dict as :mod:`postproc.report`
gives it): one function per line or block, each returning no line where the report has
nothing for it."""

from __future__ import annotations


def cad_lines(r: dict, shown: int = 4) -> list[str]:
    """The summary line of a STEP or IGES part (none for a mesh file)."""
    c = r.get("cad")
    if not c:
        return []
    names = c["solids"][:shown] + ([f"{len(c['solids']) - shown} more"] if len(c["solids"]) > shown else [])
    what = [f"{len(c['solids'])} solid{'s' * (len(c['solids']) != 1)} ({', '.join(names)})"] if names else []
    what += [f"{c['sheets']} face{'s' * (c['sheets'] != 1)} in no solid"] if c["sheets"] else []
    return [f"  CAD       {c['format']}, {' and '.join(what)}: {c['cad_faces']} faces tessellated to "
            f"{c['tessellation_mm']:g} mm ({c['triangles']} triangles, edges up to {c['max_edge_mm']:g} mm); "
            f"read {c['read_s']:.2f} s, tessellate {c['tessellate_s']:.2f} s"]


def copy_lines(r: dict) -> list[str]:
    """The summary line of a part planned on its simplified copy (none otherwise)."""
    c = r.get("planning_copy")
    if not c:
        return []
    return [f"  mesh      planned on a {c['faces']}-face copy of the {c['faces_read']} faces read, "
            f"within {c['deviation_mm']:.3f} mm of them (the clearance allows for it; --plan-faces)"]


def patch_lines(r: dict, shown: int = 8) -> list[str]:
    """Summary lines of a whole-part plan's patches (none for a plan of one surface)."""
    if r.get("up") is None:
        return []
    pats = r["patches"]
    planned = [(i, p) for i, p in enumerate(pats) if p["passes"] and not p.get("fill")]
    fills = [p for p in pats if p.get("fill")]
    idle = [p for p in pats if not p["passes"]]
    up = ", ".join(f"{x:g}" for x in r["up"])
    lines = [f"  patches   {len(planned)} planned of {len(pats) - len(fills)} (whole part, up ({up}), "
             f"{r['scannable_area_mm2']:.0f} mm² scannable)"]
    if r.get("rest"):
        lines.insert(0, f"  rests     {r['rest']['why']}")
    for i, p in planned[:shown]:
        cov = f", {100 * p['coverage']:.1f} % digitized" if p.get("coverage") is not None else ""
        e = f", e_LSCM {100 * p['e_lscm']:.2f} %" if p["e_lscm"] is not None else ""
        lines.append(f"    {i + 1:3d}  {p['area_mm2']:9.0f} mm², {p['passes']} pass{'es' if p['passes'] > 1 else ''}"
                     f"{e}, beam ({', '.join(f'{x:.2f}' for x in p['view'])}){cov}")
    if len(planned) > shown:
        lines.append(f"         and {len(planned) - shown} more")
    if fills:
        lines.append(f"    fill passes: {len(fills)}, over what the patches' passes leave undigitized")
    if idle:
        covered = sum("covered by the passes" in p.get("note", "") for p in idle)
        lines.append(f"    {len(idle)} without passes of their own ({covered} covered by others' passes, "
                     f"{sum(p['area_mm2'] for p in idle):.0f} mm² in all)")
    return lines


def orientation_lines(r: dict) -> list[str]:
    """Both orientations' coverage as planned, one line (none without the comparison)."""
    o = r.get("orientations")
    if not o:
        return []
    return ["  oriented  " + "; ".join(
        f"{k}{' (used)' if k == r.get('orientation') else ''} {100 * v['coverage']:.2f} % digitized, "
        f"{100 * v['quality_coverage']:.2f} % quality, {v['passes']} passes" for k, v in o.items()) + " (as planned)"]


def overlap_line(r: dict) -> list[str]:
    """The overlap obtained against the one asked for, one line (none with one strip)."""
    if r.get("overlap_obtained") is None:
        return []
    return [f"  overlap   {100 * r['overlap_obtained']:.1f} % obtained (asked {100 * r['overlap']:g} %) of the "
            f"{r['effective_width_mm']:.1f} mm the strips digitize, passes {r['pass_interval_mm']:.2f} mm apart"]


def denominator_line(r: dict) -> list[str]:
    """The coverage of each area it is given of (plans with view planning), one line."""
    if r.get("coverage_accessible") is None and r.get("coverage_sides") is None:
        return []

    def share(key: str, name: str) -> str:
        v = r.get(f"coverage_{key}")
        return f"{'-' if v is None else f'{100 * v:.1f} %'} of the {r[f'{key}_area_mm2']:.0f} mm² {name}"
    return [f"  of areas  {share('up', 'up-facing')}, {share('sides', 'not facing the table')}, "
            f"{share('accessible', 'accessible')}"]


def uncovered_line(r: dict) -> list[str]:
    """The area left undigitized by reason, one line (none when nothing is left)."""
    parts = [f"{v:.0f} mm² {k}" for k, v in r.get("uncovered_area_mm2", {}).items() if v >= 0.5]
    return [f"  missed    {', '.join(parts)}"] if parts else []
