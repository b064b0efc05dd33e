"""GPU batch run 3: the defaults a user gets, and the kernel variants, full resolution beside
foveated in one process on one machine (absolute times vary between machines).

    python benchmarks/gpu_batch.py SCENES_DIR OUT.json defaults|quick|tiny|variants|sparse|taa|bvh

SCENES_DIR: a copy of ../shared/scenes (scene.json + scene.glb of each). The headset's own field of
view throughout (the preset's: what `Renderer(scene, preset=...)` gives), and Foveation()'s
defaults (alpha from MAR, blur 1, the inset) at ratios 0.25 (the default) and 0.1.
- defaults: Quest 3 on the living room (plus the same rays spread uniformly) and the grey room,
  the Varjo XR-4-class preset on both, both headsets with the hidden area off as well (issue 15's
  table), Quest 3 with TAA on (its pass's cost); Quest 2 and Index on the living room; where the renderer still counts rays by default, the Quest 3
  frame with the counters on as well (what a user's frame cost before they became lazy).
- variants: shading fused into the trace launch or not x CUDA register caps (occupancy against
  spills) x the two eyes' rays for a texel in neighbouring threads (pair_eyes) at the default cap, then the inset and fused-frame identity checks;
- sparse: the trace launch's shape against the sparse-ray gap (issue 16 item 3): CUDA blocks of
  32 and 64 threads (a block's slot frees only when all its warps are done), persistent threads
  drawing texels from a counter, other thread tiles; Quest 3 and the XR-4-class display; then
  the persistent frame's identity with the plain one, on the device;
- taa: TAA's pass (issue 11's cost target) at Quest 3 and the XR-4-class display (the fused
  resolve + TAA it was timed against lost by 25 to 45 % on the H100 and is gone: BENCHMARKS.md,
  run 5);
- bvh: BVH builders and leaf sizes (default kernel variant);
- path: one source tree's per-pass ms where issues 30 to 32 look: the direct frame at 0.5 / 0.25 /
  0.1 (the inverse pass), direct + TAA (the buffer's accumulation), the path frame (path tracer,
  accumulation, denoiser); run on each tree of an A/B;
- path-caps: the path tracer's register caps (LaunchSettings.path_max_registers) at Quest 3;
- accum-caps: the buffer accumulation's register caps and block sizes
  (LaunchSettings.accumulate_max_registers / accumulate_block_dim: kernel_cache.py's ACCUM_CAPS x
  ACCUM_BLOCKS) at Quest 3 on the living room, direct + TAA and the path frame, full / 0.25 /
  0.1, then the accumulate pass's ms of every row (issue 31's 0.1 ms);
- path-fused: the path frame's primary trace and path tracer in one launch or two
  (LaunchSettings.path_fused) at Quest 3, full / 0.25 / 0.1, two launches again last (drift),
  then the fused frame's identity with the two launches', on the device;
- path-wavefront: the path tracer as a wavefront (LaunchSettings.path_wavefront: a launch a step
  over queues of live paths) against the megakernel, Quest 3 living room full / 0.25 / 0.1 (the
  megakernel again last: drift; the wavefront also uncapped, and persistent) and the XR-4-class
  grey room at 0.1, then the frames' identity on
  the device and the wavefront's queue counts per step;
- moving: a still head and gaze against a moving head (the pan path) and gaze (a saccade trace),
  at full resolution and every ratio (issue 32's moving-gaze target);
- edge: edge samples (K = 4) with TAA, read where they were taken and as their mean, and without
  TAA, and the range 4-9 with TAA, against TAA alone, Quest 3 on both rooms at 0.25 / 0.1 (issue
  31's cost), then the edge list's checks on the device (captured = direct launches; the list = its twin).
- edge-threads: the edge list's trace launch at 1 and 4 resident fills and a thread an item
  (edge_list.EDGE_LIST_WAVES 1 / 4 / 0), K = 4 and 4-9 with TAA, Quest 3 on both rooms at 0.25.
Timing: benchmarks/timing.py. Results are written after every run, so a cut-off batch keeps what
it measured. SIZE=64x64 FRAMES=2 rehearses it on the CPU. benchmarks/gpu_session.py runs it on the
GPU machine.
"""

import json
import os
import sys
import time
from dataclasses import asdict, is_dataclass
from pathlib import Path

import numpy as np

from timing import HAS_COUNT_RAYS, gpu_name, line, make_renderer, measure, relate, settings, uniform_equivalent

from fovray.render import Foveation
from fovray.render.settings import LaunchSettings
from fovray.scene import load_scene

scenes_dir, out, part = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
frames = int(os.environ.get("FRAMES", "30"))
WARMUP = 5
results = {"gpu": gpu_name(), "frames": frames, "warmup": WARMUP, "part": part, "runs": []}
t_start = time.perf_counter()


def save():
    out.write_text(json.dumps(results, indent=1))


def by_label(rows, passes=None) -> dict:
    """Each row's frame ms by its label, or with `passes` the sum of those passes' ms."""
    return {x["label"]: x["frame_ms"] if passes is None else sum(v for k, v in x["passes_ms"].items() if k in passes)
            for x in rows}


def run(name, scene, ratios=(0.25, 0.1), uniform=False, gaze=None, fixate=None, fov=None, full=True, **kw):
    """full=False: the ratios alone, without the full-resolution row."""
    t0 = time.perf_counter()
    r = make_renderer(scene, **kw)
    rows = [measure(r, label, f, frames, WARMUP, gaze=gaze, fixate=fixate) for label, f in settings(ratios, **(fov or {}))
            if full or f.enabled]
    relate(rows)
    if uniform:
        for x in rows:
            u = uniform_equivalent(r, x, frames, WARMUP, **{k: v for k, v in kw.items() if k in ("fused", "max_registers")})
            if u:
                x["uniform_equivalent"] = u
    header = {"name": name, "scene": scene.name, "triangles": scene.triangle_count, "display": f"2x{r.width}x{r.height}",
              "vfov_deg": r.vfov_deg, "preset": r.preset, "device": r.device, "bvh": r.bvh,
              "options": {k: asdict(v) if is_dataclass(v) else v for k, v in kw.items() if k != "preset"}, "frames": frames,
              "count_rays": kw.get("count_rays", False) if HAS_COUNT_RAYS else "lazy",
              "fixate": None if fixate is None else [float(v) for v in fixate], "seconds": round(time.perf_counter() - t0, 1)}
    print(f"== {name}: {scene.name} {header['display']} vfov {r.vfov_deg:g} {kw} ({header['seconds']} s)", flush=True)
    for x in rows:
        print(line(x), flush=True)
        if "uniform_equivalent" in x:
            u = x["uniform_equivalent"]
            print(f"    same rays, uniform {u['size'][0]}x{u['size'][1]}: {u['frame_ms']:.3f} ms", flush=True)
    results["runs"].append({"header": header, "rows": rows})
    save()
    del r
    return rows


room = load_scene(scenes_dir / "modern_living_room_wig42")
grey = load_scene(scenes_dir / "grey_white_room_wig42")

if part == "defaults":
    run("quest3_room", room, preset="quest3", uniform=True)
    run("varjo_xr4_room", room, preset="varjo_xr4")  # issue 15: where foveation should pay most
    run("quest3_room_taa", room, preset="quest3", taa=True)  # issue 11: TAA's cost (the taa pass's ms)
    run("quest3_grey_room", grey, preset="quest3")
    run("varjo_xr4_grey_room", grey, preset="varjo_xr4")
    run("quest3_room_no_hidden_area", room, preset="quest3", hidden_area=False)
    run("varjo_xr4_room_no_hidden_area", room, preset="varjo_xr4", hidden_area=False)
    run("quest3_grey_room_no_hidden_area", grey, preset="quest3", hidden_area=False)
    run("varjo_xr4_grey_room_no_hidden_area", grey, preset="varjo_xr4", hidden_area=False)
    run("quest2_room", room, ratios=(0.25,), preset="quest2")
    run("index_room", room, ratios=(0.25,), preset="index")
    if HAS_COUNT_RAYS:  # the renderer's own default today: per-row atomic counters on
        run("quest3_room_counting", room, ratios=(0.25,), preset="quest3", count_rays=True)
    run("quest3_room_gaze_vase", room, preset="quest3", fixate=room.gaze_target("red_vase_top").position)

elif part == "tiny":  # what a lease of a minute can hold: the defaults' bar, TAA's cost, the big display
    run("quest3_room", room, preset="quest3")
    run("quest3_room_taa", room, preset="quest3", taa=True)
    run("varjo_xr4_room", room, preset="varjo_xr4")

elif part == "quick":  # the VR bar alone, for a lease of a minute or two
    run("quest3_room", room, preset="quest3")
    run("quest2_room", room, ratios=(0.25,), preset="quest2")
    run("index_room", room, ratios=(0.25,), preset="index")
    run("quest3_grey_room", grey, preset="quest3")

elif part == "variants":
    variants = {}
    # cap 80 and unpaired eyes: the default; a cut-off batch keeps the likeliest winners
    for cap, pair in ((80, False), (80, True), (None, False), (72, False), (64, False)):
        for fused in (False, True):
            tag = ("fused" if fused else "two_passes") + (f"_r{cap}" if cap else "_uncapped") + ("_paired" if pair else "")
            rows = run(f"quest3_room_{tag}", room, preset="quest3", fused=fused, max_registers=cap, pair_eyes=pair)
            variants[(fused, cap, pair)] = sum(x["frame_ms"] for x in rows)  # full + every ratio: no setting is favoured
    best_fused, best_cap, best_pair = min(variants, key=variants.get)
    results["variant_sums_ms"] = {f"fused={f} max_registers={c} pair_eyes={p}": v for (f, c, p), v in variants.items()}
    results["best_variant"] = kv = dict(fused=best_fused, max_registers=best_cap, pair_eyes=best_pair)
    print(f"best variant (sum of frame ms over full and ratios): {kv}", flush=True)
    save()

    # On this device, inside the inset the foveated image must be the full-resolution one, pixel for
    # pixel; and shading fused into the trace launch must give the same frame.
    vase = room.gaze_target("red_vase_top").position
    check = make_renderer(room, preset="quest3", foveation=Foveation(enabled=False))
    full_img = check.render(fixate=vase).image.copy()
    check.set_foveation(Foveation(ratio=0.1))
    f = check.render(fixate=vase)
    fov_img, sc = f.image.copy(), f.sidecar()["foveation"]
    W, H = check.width, check.height
    yy, xx = np.mgrid[0:H, 0:2 * W]
    eye = xx // W
    gx = np.where(eye == 0, f.gaze_px[0][0], f.gaze_px[1][0])
    gy = np.where(eye == 0, f.gaze_px[0][1], f.gaze_px[1][1])
    # within r0 the inset alone (beyond it the inverse pass blends in the buffer across overlap_px)
    r0 = sc["inset"].get("r0_px", sc["inset"]["radius_px"])
    rin = np.where(eye == 0, r0[0], r0[1])
    inside = np.hypot(xx % W + 0.5 - gx, yy + 0.5 - gy) < rin
    same = float(np.mean(np.all(full_img[inside] == fov_img[inside], axis=-1))) if inside.any() else None
    del check
    # the default is fused (run 3): the other way is two passes
    other = make_renderer(room, preset="quest3", foveation=Foveation(ratio=0.1), fused=not LaunchSettings().fused)
    results["checks"] = {"inset_radius_px": sc["inset"]["radius_px"], "r0_px": r0, "inset_pixels": int(inside.sum()),
                         "inset_identical": same,
                         "fused_identical": bool(np.array_equal(other.render(fixate=vase).image, fov_img))}
    del other
    print(f"checks: {results['checks']}", flush=True)
    save()

elif part == "sparse":
    shapes = (("default", {}), ("persistent", dict(persistent=True)), ("block32", dict(block_dim=32)),
              ("block64", dict(block_dim=64)), ("persistent_block64", dict(persistent=True, block_dim=64)),
              ("tile8x4", dict(tile=(8, 4))), ("tile4x8", dict(tile=(4, 8))), ("two_passes_persistent", dict(fused=False, persistent=True)))
    sums = {}
    for tag, kw in shapes:
        sums[tag] = sum(x["frame_ms"] for x in run(f"quest3_room_{tag}", room, preset="quest3", **kw))
    results["shape_sums_ms"] = sums
    best = min(sums, key=sums.get)
    print(f"best launch shape (sum of frame ms over full and ratios): {best}", flush=True)
    xr4 = list(shapes[:3]) + ([] if best in dict(shapes[:3]) else [(best, dict(shapes)[best])])
    for tag, kw in xr4:  # the big display: the default, the two likeliest, and the Quest 3 winner
        run(f"varjo_xr4_room_{tag}", room, preset="varjo_xr4", **kw)
    vase = room.gaze_target("red_vase_top").position
    imgs = [make_renderer(room, preset="quest3", foveation=Foveation(ratio=0.1), persistent=p).render(fixate=vase).image.copy()
            for p in (False, True)]
    results["checks"] = {"persistent_identical": bool(np.array_equal(*imgs))}
    print(f"checks: {results['checks']}", flush=True)
    save()

elif part == "taa":  # issue 11: TAA's pass; issue 31: what each of the accumulation's settings costs
    from fovray.render.accumulate import AccumulationSettings
    from fovray.render.taa import TaaSettings

    run("quest3_room_taa", room, preset="quest3", taa=True)
    run("quest3_room_taa_bilinear_history", room, preset="quest3", taa=True,
        accumulation=AccumulationSettings(sharp_history=False))
    run("quest3_room_taa_whole_texel_jitter", room, preset="quest3", taa=True,
        taa_settings=TaaSettings(buffer_jitter_px=0.0))
    run("quest3_room_taa_cell_clip", room, preset="quest3", taa=True,
        accumulation=AccumulationSettings(cell_clip="silhouettes"))
    run("varjo_xr4_room_taa", room, preset="varjo_xr4", taa=True)

elif part == "bvh":  # BVH builders and leaf sizes, with the default kernel variant
    for bvh, leaf in (("cubql", 2), ("cubql", 4), ("sah", None), ("lbvh", None)):
        run(f"quest3_room_bvh_{bvh}_leaf{leaf or 'default'}", room, preset="quest3", bvh=bvh, bvh_leaf=leaf)
elif part == "path":
    run("quest3_room", room, ratios=(0.5, 0.25, 0.1), preset="quest3")
    run("quest3_room_taa", room, preset="quest3", taa=True)
    run("quest3_room_path", room, preset="quest3", shading="path")

elif part == "path-caps":
    for cap in (80, None, 128, 96, 64):
        run(f"quest3_room_path_r{cap or 'none'}", room, preset="quest3", shading="path", path_max_registers=cap)

elif part == "accum-caps":  # issue 31: the accumulation's occupancy against its spills
    from kernel_cache import ACCUM_BLOCKS, ACCUM_CAPS

    table = []
    for block in ACCUM_BLOCKS:
        for cap in ACCUM_CAPS:
            for shading, kw in (("taa", dict(taa=True)), ("path", dict(shading="path"))):
                rows = run(f"quest3_room_{shading}_accum_r{cap or 'none'}_b{block}", room, preset="quest3",
                           accumulate_max_registers=cap, accumulate_block_dim=block, **kw)
                table += [(shading, cap, block, x["label"], x["passes_ms"].get("accumulate")) for x in rows]
    print("accumulate pass, ms (frame | cap | block | row):", flush=True)
    for shading, cap, block, label, ms in table:
        print(f"  {shading:4s} | {cap or 'none':>4} | {block:3d} | {label:24s} | "
              f"{'-' if ms is None else f'{ms:.3f}'}", flush=True)

elif part == "path-fused":  # issue 30: the primary trace and the path tracer in one launch
    sums = {}
    for tag, fused in (("two_launches", False), ("fused", True), ("two_launches_again", False)):
        rows = run(f"quest3_room_path_{tag}", room, preset="quest3", shading="path", path_fused=fused)
        sums[tag] = by_label(rows)
        # the traced passes alone, per row: gbuffer + path against gbuffer+path
        sums[tag + "_trace_passes"] = by_label(rows, ("gbuffer", "path", "gbuffer+path"))
    results["frame_ms"] = sums
    vase = room.gaze_target("red_vase_top").position
    frames_ = []
    for fused in (False, True):
        r = make_renderer(room, preset="quest3", foveation=Foveation(ratio=0.1), shading="path", path_fused=fused)
        f = r.render(fixate=vase)
        frames_.append((f.image.copy(), f.lp_aov("color").copy(), f.lp_aov("depth").copy()))
        del r
    (i0, c0, d0), (i1, c1, d1) = frames_
    results["checks"] = {"path_fused_identical": bool(np.array_equal(i0, i1)),
                         "color_identical": bool(c0.tobytes() == c1.tobytes()),
                         "depth_identical": bool(d0.tobytes() == d1.tobytes()),
                         "color_max_abs_diff": float(np.nanmax(np.abs(c0 - c1)))}
    print(f"frame ms: {sums}", flush=True)
    print(f"checks: {results['checks']}", flush=True)
    save()

elif part == "path-wavefront":  # issue 32: a queue of live paths, so no warp waits on one long traversal
    sums, path_passes = {}, ("path", "path-wavefront")
    # the wavefront's steps spill at the cap of 80 and take 127 and 114 registers uncapped (16
    # warps an SM): both; persistent: each step as resident threads striding over its queue (the
    # trace pass persistent too); the megakernel again last
    for tag, kw in (("megakernel", {}), ("wavefront", dict(path_wavefront=True)),
                    ("wavefront_uncapped", dict(path_wavefront=True, path_max_registers=None)),
                    ("wavefront_persistent", dict(path_wavefront=True, persistent=True)), ("megakernel_again", {})):
        rows = run(f"quest3_room_path_{tag}", room, preset="quest3", shading="path", **kw)
        sums[tag] = by_label(rows)
        sums[tag + "_path_pass"] = by_label(rows, path_passes)
    for tag, wave in (("megakernel", False), ("wavefront", True)):  # issue 30's XR-4 bar
        rows = run(f"varjo_xr4_grey_room_path_{tag}", grey, ratios=(0.1,), full=False, preset="varjo_xr4",
                   shading="path", path_wavefront=wave)
        sums["xr4_grey_" + tag] = by_label(rows)
        sums["xr4_grey_" + tag + "_path_pass"] = by_label(rows, path_passes)
    results["frame_ms"] = sums
    vase = room.gaze_target("red_vase_top").position
    checks = {}
    for label, fov in (("ratio 0.1", Foveation(ratio=0.1)), ("full", Foveation(enabled=False))):
        got = {}
        for tag, kw in (("megakernel", {}), ("wavefront", dict(path_wavefront=True)),
                        ("wavefront_persistent", dict(path_wavefront=True, persistent=True))):
            r = make_renderer(room, preset="quest3", foveation=fov, shading="path", **kw)
            f = r.render(fixate=vase)
            got[tag] = (f.image.copy(), f.lp_aov("color").copy(), f.rays)
            if kw:
                checks[f"{label} {tag} queue_counts"] = r.graph.pass_named("path-wavefront").queue_counts()
            del r
        i0, c0, n0 = got.pop("megakernel")
        for tag, (i1, c1, n1) in got.items():
            checks[f"{label} {tag}"] = {"image_identical": bool(np.array_equal(i0, i1)),
                                        "color_identical": bool(c0.tobytes() == c1.tobytes()),
                                        "rays_identical": n0 == n1, "rays": n1,
                                        "color_max_abs_diff": float(np.nanmax(np.abs(c0 - c1)))}
    results["checks"] = checks
    print(f"frame ms: {sums}", flush=True)
    print(f"checks: {checks}", flush=True)
    save()

elif part == "moving":
    from timing import measure_moving, measure_still_along

    for shading in ("direct", "path"):
        r = make_renderer(room, preset="quest3", shading=shading)
        rows = []
        for label, f in settings((0.5, 0.25, 0.1)):
            still = measure(r, label, f, frames, WARMUP)
            moving = measure_moving(r, label, f, frames, WARMUP)
            matched = measure_still_along(r, label, f, frames, WARMUP)  # the moving frames' views, held still
            rows.append({"label": label, "still_ms": still["frame_ms"], "moving_ms": moving["frame_ms"],
                         "moving_over_still": moving["frame_ms"] / still["frame_ms"],
                         "still_along_ms": matched["frame_ms"],
                         "moving_over_still_along": moving["frame_ms"] / matched["frame_ms"],
                         "still_passes_ms": still["passes_ms"], "moving_passes_ms": moving["passes_ms"],
                         "still_along_passes_ms": matched["passes_ms"]})
            print(f"  {shading:<6} {label:<10} still {still['frame_ms']:.3f} ms, moving {moving['frame_ms']:.3f} ms "
                  f"({rows[-1]['moving_over_still']:.2f}x), the same views held still {matched['frame_ms']:.3f} ms "
                  f"({rows[-1]['moving_over_still_along']:.2f}x)", flush=True)
        results["runs"].append({"header": {"name": f"quest3_room_moving_{shading}", "display": f"2x{r.width}x{r.height}"},
                                "rows": rows})
        save()
        del r

elif part == "edge":  # issue 31: what edge samples (K = 4, and the range 4-9) and their read where they were taken cost, with TAA
    for scene in (room, grey):
        run(f"quest3_{scene.name}_taa", scene, preset="quest3", taa=True)
        run(f"quest3_{scene.name}_taa_edge4", scene, preset="quest3", taa=True, edge_samples=4, full=False)
        run(f"quest3_{scene.name}_taa_edge4_mean", scene, preset="quest3", taa=True, edge_samples=4, edge_read="mean",
            full=False)
        run(f"quest3_{scene.name}_edge4", scene, preset="quest3", edge_samples=4, full=False)
        # the K range (docs/edge_samples.md): at Quest 3's width nearly every edge texel takes KMAX
        run(f"quest3_{scene.name}_taa_edge4_9", scene, preset="quest3", taa=True, edge_samples=(4, 9), full=False)
    # the list of edge samples (render/edge_list.py) on the device: Warp's scan inside the captured
    # graph gives the frame of direct launches, and the list is its twin of the frame's counts
    frames_of = [make_renderer(room, preset="quest3", edge_samples=(4, 9), use_graph=g) for g in (True, False)]
    imgs = [[r.render().image.copy() for _ in range(2)][-1] for r in frames_of]  # the second: replayed
    checks = {"edge_captured_identical": bool(np.array_equal(*imgs))}
    try:
        from fovray.render.edge_list import edge_items_np
    except ImportError:  # a tree from before the list
        edge_items_np = None
    if edge_items_np is not None:
        el = {p.name: p for p in frames_of[0].graph.passes}["edge-samples"].args.list
        total = int(el.ends.numpy()[-1, -1])
        want = edge_items_np(frames_of[0].read_buffer("edge_rays").numpy())
        checks.update(edge_list_twin=bool(np.array_equal(el.items.numpy()[:total], want)), edge_list_items=total,
                      edge_threads=el.n_threads)
    results["checks"] = checks
    print(f"checks: {checks}", flush=True)
    save()

elif part == "edge-threads":  # issue 31: the edge list's trace launch, in resident fills (0: a thread an item)
    from fovray.render import edge_list

    default_waves = edge_list.EDGE_LIST_WAVES
    for waves in (1, 4, 0):
        edge_list.EDGE_LIST_WAVES = waves
        for scene in (room, grey):
            for k, tag in ((4, "edge4"), ((4, 9), "edge4_9")):
                run(f"quest3_{scene.name}_taa_{tag}_waves{waves}", scene, ratios=(0.25,), preset="quest3", taa=True,
                    edge_samples=k, full=False)
    edge_list.EDGE_LIST_WAVES = default_waves
    save()

else:
    sys.exit(f"part {part!r} is unknown: allowed defaults, quick, tiny, variants, sparse, taa, bvh, path, path-caps, "
             "accum-caps, path-fused, path-wavefront, moving, edge, edge-threads")
print(f"done in {time.perf_counter() - t_start:.0f} s", flush=True)
