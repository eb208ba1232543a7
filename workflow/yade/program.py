# ---------------------------------------------------------------------------------------------------------
# The program: the same for every scene (forcechains' workflow/yade/program.py, copied here as it is; the
# project never imports it). It uses the numbers above and YADE's names (O, utils, ViscElMat, ...).
# ---------------------------------------------------------------------------------------------------------

DISK_COLOR, WALL_COLOR = (0.6, 0.6, 0.6), (0.2, 0.3, 0.8)  # utils bodies without a colour reseed Python's random
RUN = {}
"""Where the run stands (phase, material and wall ids, punch start, next depth): O.tags["forcechains"] in restarts."""
PROBED = {}
"""What the probe read inside the last observed step."""
COUNTS = {"atom_steps": 0, "seconds": 0.0}
"""Disks x steps and wall seconds of stepping since the last restart."""
LOG_STREAM = []


def say(*words):
    """One line to the log file (which forcechains follows) and to the screen."""
    line = " ".join(str(word) for word in words)
    print(line, flush=True)
    LOG_STREAM[0].write(line + "\n")
    LOG_STREAM[0].flush()


# -- the simulation: materials, engines, bodies ------------------------------------------------------------


def new_simulation():
    """An empty simulation with the law's materials and the engines, time step TIMESTEP."""
    O.reset()

    def material(label, angle):
        return O.materials.append(ViscElMat(kn=MATERIAL_KN, ks=MATERIAL_KS, cn=MATERIAL_CN, cs=0.0,
                                            frictionAngle=angle, label=label))  # density unused: add_disk sets masses

    materials = {"disks": material("disks", DISK_ANGLE), "walls": material("walls", WALL_ANGLE),
                 "sides": material("sides", SIDE_ANGLE)}
    disks, walls, sides = materials["disks"], materials["walls"], materials["sides"]
    friction = MatchMaker(matches=((disks, disks, DISK_ANGLE), (disks, walls, WALL_ANGLE), (disks, sides, SIDE_ANGLE)))
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()], verletDist=SKIN),
        InteractionLoop(
            [Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
            [Ip2_ViscElMat_ViscElMat_ViscElPhys(frictAngle=friction)],  # per pair of materials
            [Law2_ScGeom_ViscElPhys_Basic()],
        ),
        # armed for one step by observe(): reads the forces of this step's positions, before they move
        PyRunner(command="probe()", iterPeriod=1, initRun=True, dead=True, label="probe"),
        NewtonIntegrator(damping=0.0, gravity=(0.0, -GRAVITY, 0.0)),  # YADE's default damping is 0.2
    ]
    O.dt = TIMESTEP
    RUN.update(materials=materials, walls={})


def add_disk(x, y, radius):
    """A disk of the bed: a sphere with the disk's mass and inertia, moving in the xy plane only; its body id."""
    body = utils.sphere((x, y, 0.0), radius, material=RUN["materials"]["disks"], color=DISK_COLOR)
    mass = AREAL_DENSITY * math.pi * radius * radius  # rho t pi r^2
    inertia = DISK_INERTIA * mass * radius * radius  # m r^2 / 2 about z (x and y are blocked)
    body.state.mass, body.state.inertia = mass, (inertia, inertia, inertia)
    body.state.blockedDOFs = "zXY"
    return O.bodies.append(body)


def add_wall(name, centre, extents, material):
    """A fixed box whose face is a wall (its lever arm r - delta/2, as LIGGGHTS' walls); the body."""
    body = utils.box(centre, extents, fixed=True, material=RUN["materials"][material], color=WALL_COLOR)
    RUN["walls"][str(O.bodies.append(body))] = name
    return body


def fill():
    """The disks of FILL_FILE (body id = line - 2: disk k is snapshot id k + 1, or the file's id), then the walls.

    A state's file (STATE) also gives each disk its velocity and spin.
    """
    ids = {}
    with open(FILL_FILE) as stream:
        for row in csv.DictReader(stream):
            body = add_disk(float(row["x"]), float(row["y"]), float(row["radius"]))
            if "id" in row:
                ids[str(body)] = int(row["id"])
                O.bodies[body].state.vel = (float(row["vx"]), float(row["vy"]), 0.0)
                O.bodies[body].state.angVel = (0.0, 0.0, float(row["omegaz"]))
    if ids:
        RUN["ids"] = ids
    add_walls()
    say(MARKER, "filled", len(disks()))


def snapshot_id(body):
    """The snapshot id of a disk's body id: its state's, or body + 1."""
    return RUN.get("ids", {}).get(str(body), body + 1)


def add_walls():
    """The bottom (if BOTTOM) and the side walls, boxes WALL_THICKNESS thick outside the box."""
    if BOTTOM:
        add_wall("bottom", (0.5 * WIDTH, -0.5 * WALL_THICKNESS, 0.0),
                 (0.5 * WIDTH + WALL_THICKNESS, 0.5 * WALL_THICKNESS, HALF_Z), "walls")
    for x in (-0.5 * WALL_THICKNESS, WIDTH + 0.5 * WALL_THICKNESS):
        add_wall("sides", (x, 0.5 * FILL_HEIGHT, 0.0),
                 (0.5 * WALL_THICKNESS, 0.5 * FILL_HEIGHT + WALL_THICKNESS, HALF_Z), "sides")


def disks():
    """The disks (spheres) now in the simulation, by body id."""
    return [body for body in O.bodies if isinstance(body.shape, Sphere)]


def kinetic_energy(bodies):
    """Translational plus rotational kinetic energy of `bodies`, J."""
    return sum(0.5 * b.state.mass * b.state.vel.squaredNorm() + 0.5 * b.state.inertia[2] * b.state.angVel.squaredNorm()
               for b in bodies)


def run(steps):
    """Run `steps` steps, timed: O.step() in a loop, which raises YADE's errors at once (O.run(steps, True) is no
    faster: its wait polls every 40 ms)."""
    started = time.monotonic()
    for _ in range(steps):
        O.step()
    COUNTS["seconds"] += time.monotonic() - started
    COUNTS["atom_steps"] += steps * len(disks())


# -- the phases ----------------------------------------------------------------------------------------------


def settle(phase):
    """Run SETTLE_CHUNK steps at a time until the mean kinetic energy per disk is below SETTLE_MEAN_KE, or
    SETTLE_CHUNKS chunks (the scene's maximum time) have run."""
    for _ in range(SETTLE_CHUNKS):
        run(SETTLE_CHUNK)
        bodies = disks()
        energy = kinetic_energy(bodies)
        say(MARKER, "thermo", phase, O.iter, len(bodies), repr(energy), repr(energy / len(bodies)))
        if energy / len(bodies) < SETTLE_MEAN_KE:
            return


def level():
    """Delete the disks reaching above the bed height (y + r > BED_HEIGHT), as the other engines' delete_atoms."""
    for body in disks():
        if body.state.pos[1] + body.shape.radius > BED_HEIGHT:
            O.bodies.erase(body.id)
    say(MARKER, "levelled", len(disks()))


def place_punch(face=None):
    """The punch face at `face` (m), or on the top of the highest disk under it (centre within the half width plus
    its radius), moving down at PUNCH_VELOCITY from this step on."""
    centre, half = 0.5 * WIDTH, 0.5 * PUNCH_WIDTH
    top = face if face is not None else max(
        [b.state.pos[1] + b.shape.radius for b in disks() if abs(b.state.pos[0] - centre) < half + b.shape.radius],
        default=0.0)
    if top <= 0.0:
        raise RuntimeError(f"no disk under the punch face at step {O.iter}: widen [punch] width")
    punch = add_wall("punch", (centre, top + 0.5 * PUNCH_HEIGHT, 0.0), (half, 0.5 * PUNCH_HEIGHT, HALF_Z), "walls")
    punch.state.vel = (0.0, -PUNCH_VELOCITY, 0.0)  # kinematic: fixed, moved by NewtonIntegrator at this velocity
    RUN.update(punch_y0=top, punch_step0=O.iter, next_depth=0)
    say(MARKER, "punch", repr(top), O.iter)


def probe():
    """Inside an observed step, after the contact forces and before the integration: the state of this step.

    A contact's normalForce + shearForce is the force on its body id2 from id1; for a wall (a box) id1 is the box.
    """
    walls = {int(body): name for body, name in RUN["walls"].items()}
    particles = []
    for b in disks():
        force = O.forces.f(b.id, sync=True)  # contacts only: gravity is NewtonIntegrator's
        particles.append((snapshot_id(b.id), b.state.pos[0], b.state.pos[1], b.shape.radius, force[0],
                          force[1] - b.state.mass * GRAVITY, b.state.mass))
    pairs, on_walls, wall_forces = [], [], {name: [0.0, 0.0] for name in WALL_IDS}
    for i in O.interactions:
        if not i.isReal:
            continue
        force, point = i.phys.normalForce + i.phys.shearForce, i.geom.contactPoint
        if i.id1 not in walls and i.id2 not in walls:
            pairs.append((snapshot_id(i.id1), snapshot_id(i.id2), -force[0], -force[1], point[0], point[1]))  # id1
            continue
        disk, wall, sign = (i.id2, walls[i.id1], 1.0) if i.id1 in walls else (i.id1, walls[i.id2], -1.0)
        on_walls.append((snapshot_id(disk), WALL_IDS[wall], sign * force[0], sign * force[1], point[0], point[1]))
        wall_forces[wall][0] -= sign * force[0]  # the bed on the wall: minus the wall's forces on the disks
        wall_forces[wall][1] -= sign * force[1]
    bodies = disks()
    PROBED.update(step=O.iter, particles=particles, pairs=pairs, walls=on_walls, wall_forces=wall_forces,
                  energy=kinetic_energy(bodies), disks=len(bodies))


def observe():
    """Run one step with the probe armed; what it read (the state of that step)."""
    probe_engine = [engine for engine in O.engines if engine.label == "probe"][0]
    probe_engine.dead = False
    run(1)
    probe_engine.dead = True
    return PROBED


def write_table(path, header, rows):
    """A CSV file of `rows` (integers as they are, floats with 17 digits: exactly), written under a temporary name."""
    temporary = path + ".tmp"
    with open(temporary, "w") as stream:
        stream.write(",".join(header) + "\n")
        for row in rows:
            stream.write(",".join(str(v) if isinstance(v, int) else "%.17g" % v for v in row) + "\n")
    os.replace(temporary, path)


def write_snapshot(stem, observed):
    """The observed state in forcechains' CSV interchange: STEM.particles.csv, STEM.contacts.csv.

    Particles: id, centre, radius, total force (contacts and gravity, N), mass (kg). Contacts: the force on
    i due to j (N) and the contact point (m); pairs, then walls (j = -1 bottom, -2 sides, -3 punch).
    """
    write_table(stem + PARTICLES_SUFFIX, ["id", "x", "y", "radius", "fx", "fy", "mass"], observed["particles"])
    write_table(stem + CONTACTS_SUFFIX, ["i", "j", "fx", "fy", "cx", "cy"], observed["pairs"] + observed["walls"])


def indent():
    """Move the punch down to each depth of SNAPSHOTS; a forces line every LOG_EVERY steps and at each depth, a
    snapshot at each depth's exact step, a restart file after it."""
    step0 = RUN["punch_step0"]
    walls = ["punch"] + [name for name in ("bottom", "sides") if name in RUN["walls"].values()]
    for k in range(RUN["next_depth"], len(SNAPSHOTS)):
        depth, steps, stem = SNAPSHOTS[k]
        target = step0 + steps
        while True:
            logged = step0 + LOG_EVERY * ((O.iter - step0) // LOG_EVERY + 1)  # the next LOG_EVERY step
            if min(logged, target) > O.iter:
                run(min(logged, target) - O.iter)
            if O.iter == target:
                break
            report_indent(observe(), walls)
        observed = report_indent(observe(), walls)
        write_snapshot(stem, observed)
        say(MARKER, "snapshot", repr(depth), observed["step"])
        RUN["next_depth"] = k + 1
        if k + 1 < len(SNAPSHOTS):
            save_restart(f"indent-{stem.rsplit('-', 1)[1]}")


def report_indent(observed, walls):
    """The thermo and forces lines of an observed indent step; the observation."""
    say(MARKER, "thermo", "indent", observed["step"], observed["disks"], repr(observed["energy"]),
        repr(observed["energy"] / observed["disks"]))
    say(MARKER, "forces", observed["step"], *[repr(v) for wall in walls for v in observed["wall_forces"][wall]])
    return observed


# -- restarts and phases ---------------------------------------------------------------------------------------


def save_restart(name):
    """O.save everything (bodies, contacts and their shear history, engines, O.iter, RUN) as restart/NAME.yade.gz,
    and go on from the file: a run resumed from it is then this run, bit for bit (loading rebuilds the collider's
    potential contacts in another order, which changes the round-off of the force sums)."""
    say(MARKER, "ran", COUNTS["atom_steps"], repr(COUNTS["seconds"]))
    COUNTS.update(atom_steps=0, seconds=0.0)
    O.tags["forcechains"] = json.dumps(RUN)
    path = f"{RESTART_DIR}/{name}.yade.gz"
    O.save(f"{RESTART_DIR}/{name}.tmp.yade.gz")
    os.replace(f"{RESTART_DIR}/{name}.tmp.yade.gz", path)
    O.load(path)
    say(MARKER, "restart", O.iter, path)


def end_phase(phase, following):
    """Write the restart file of the end of `phase`; the run goes on with `following`."""
    RUN["phase"] = following
    save_restart(phase)
    say(MARKER, "phase", phase, "done", O.iter)


def main(arguments):
    """The whole run, or (``--resume RESTART``) the rest of it from a restart file of this script."""
    resume = arguments[:1] == ["--resume"]
    os.makedirs(RESTART_DIR, exist_ok=True)
    os.makedirs(SNAPSHOT_DIR, exist_ok=True)
    LOG_STREAM.append(open(RESUME_LOG_FILE if resume else LOG_FILE, "w"))
    if resume:
        O.load(arguments[1])
        RUN.update(json.loads(O.tags["forcechains"]))
        say(MARKER, "resumed", RUN["phase"], O.iter, arguments[1])
    else:
        new_simulation()
        fill()
        RUN["phase"] = "settle_fill"
    if RUN["phase"] == "settle_fill":
        if not STATE:  # a state continues an exported bed: no pour, no settle
            settle("settle_fill")
            level()
        end_phase("settle_fill", "settle_level")
    if RUN["phase"] == "settle_level":
        if not STATE:
            settle("settle_level")
        if PUNCH:
            place_punch(PUNCH_FACE if STATE else None)
        end_phase("settle_level", "indent" if PUNCH else "done")
    if RUN["phase"] == "indent":
        indent()
        end_phase("indent", "done")
