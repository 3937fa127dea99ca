#!/usr/bin/python3
"""Runs damprig's DEM and LIGGGHTS on the same damper scene and prints one comparison.

usage: run.py <dem_bench binary> <scene.toml> [--spin-up S] [--hold S] [--dt S]
              [--stiffness-scale X] [--work DIR]

Both codes get the same beads, layout, contact law (Hertz-Mindlin with restitution damping,
tension allowed, history tangential spring), flat walls, modulus scale and time step. damprig is
also run with its own settings (real modulus, dt from 30 steps per contact) for the speed row.
CPU time is taken from the kernel (the machine is shared); wall time is reported beside it.
"""
import json
import os
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def cpu_of_child(cmd, **kw):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    wall = time.monotonic() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"{cmd[0]} failed ({proc.returncode}):\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    return proc, after.ru_utime - before.ru_utime, wall


def damprig(bench, scene, args):
    proc, _, _ = cpu_of_child([bench, scene, "--repeats", "1"] + args)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main():
    bench, scene = sys.argv[1], sys.argv[2]
    opts = dict(zip(sys.argv[3::2], sys.argv[4::2]))
    spin_up = opts.get("--spin-up", "0.1")
    hold = opts.get("--hold", "0.1")
    dt = opts.get("--dt", "2e-6")
    scale = opts.get("--stiffness-scale", "0.01")
    work = opts.get("--work", "/tmp/damprig-liggghts")
    os.makedirs(work, exist_ok=True)
    common = ["--spin-up", spin_up, "--hold", hold, "--wall-curvature", "0"]

    # damprig at the LIGGGHTS settings (also writes the shared initial layout).
    # A softened bed overlaps more: the 2 % default bound is raised to 10 % for this row.
    same = damprig(bench, scene, common + ["--stiffness-scale", scale, "--dt", dt,
                                           "--max-overlap-ratio", "0.1",
                                           "--layout-out", f"{work}/layout.txt"])
    # damprig at its own settings: real modulus, 30 steps per contact.
    own = damprig(bench, scene, common)

    subprocess.run(["/usr/bin/python3", f"{HERE}/make_input.py", scene, f"{work}/layout.txt", work,
                    "--spin-up", spin_up, "--hold", hold, "--dt", dt, "--stiffness-scale", scale],
                   check=True, capture_output=True)
    proc, cpu, wall = cpu_of_child(["liggghts", "-in", "in.damper", "-log", "log.liggghts"], cwd=work)
    log = open(f"{work}/log.liggghts").read().splitlines()
    steps = atoms = None
    pair = neigh = loop = None
    for line in log:
        if line.startswith("Loop time of"):
            parts = line.split()
            loop, steps, atoms = float(parts[3]), int(parts[8]), int(parts[11])
        if line.startswith("Pair  time"):
            pair = float(line.split("=")[1].split()[0])
        if line.startswith("Neigh time"):
            neigh = float(line.split("=")[1].split()[0])
    # Kinetic energies at the start and the end of the long run.
    rows = [l.split() for l in log if l.strip() and l.split()[0].isdigit() and len(l.split()) == 4]
    ke0 = float(rows[0][2]) + float(rows[0][3])
    ke1 = float(rows[-1][2]) + float(rows[-1][3])
    av = [list(map(float, l.split())) for l in open(f"{work}/averages.txt") if not l.startswith("#")]
    window = av[1][0] - av[0][0]
    dtf = float(dt)
    work_frame = sum(r[1] for r in av) * window * dtf
    mean_fx = sum(r[2] for r in av) / len(av)
    mean_fy = sum(r[3] for r in av) / len(av)
    lig = {
        "code": "liggghts",
        "beads": atoms,
        "steps": steps,
        "dt_s": dtf,
        "particle_steps_per_cpu_s": atoms * steps / cpu,
        "particle_steps_per_wall_s": atoms * steps / wall,
        "cpu_s_per_simulated_s": cpu / (steps * dtf),
        "pair_plus_neigh_s_of_loop": [pair + neigh, loop],
        "mean_wall_force_gear_frame_n": [mean_fx, mean_fy],
        "dissipated_j": work_frame - (ke1 - ke0),
    }
    print(json.dumps({"damprig_same_settings": same, "damprig_own_settings": own, "liggghts": lig},
                     indent=1))
    ratio = same["median_particle_steps_per_cpu_s"] / lig["particle_steps_per_cpu_s"]
    print(f"speed ratio damprig/liggghts per particle-step (same settings, CPU time): {ratio:.2f}")


if __name__ == "__main__":
    main()
