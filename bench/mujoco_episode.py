#!/usr/bin/env python3
"""Times the scripted pickup episode of `myogrip bench sim` in MuJoCo.

Loads the MJCF written by `myogrip export-mjcf --object Cuboid0`, replays the script that
the file carries in its <custom> numerics (grasp targets for steps 1-750, open after; the
base trajectory of docs/method.md §6.6: hold to 450, rise by `pickup_lift_m` over 451-550,
hold to 650, descend over 651-750), one mj_step per 0.01 s control step, and prints one
JSON object with the same keys as `myogrip bench sim --json`. Only mj_step is timed.
"""
import argparse
import json
import time

import mujoco


def base_height(step, lift):
    if step <= 450:
        return 0.0
    if step <= 550:
        return lift * (step - 450) / 100.0
    if step <= 650:
        return lift
    if step <= 750:
        return lift * (750 - step) / 100.0
    return 0.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mjcf")
    ap.add_argument("--episodes", type=int, default=5)
    args = ap.parse_args()

    model = mujoco.MjModel.from_xml_path(args.mjcf)
    data = mujoco.MjData(model)
    grasp = list(model.numeric("pickup_grasp_targets_rad").data)
    steps, grasp_end = (int(v) for v in model.numeric("pickup_steps").data)
    lift = float(model.numeric("pickup_lift_m").data[0])
    base_act = model.actuator("base").id
    joint_acts = [model.actuator(model.actuator(i).name).id for i in range(model.nu) if i != base_act]
    obj = model.geom(model.body("object").geomadr[0]).id
    tips = {model.geom(n).id for n in
            ("thumb_distal", "index_distal", "middle_distal", "ring_distal", "little_distal")}

    total = contact = 0.0
    n_steps = n_contact = 0
    held_all = True
    for episode in range(args.episodes + 1):  # episode 0 warms up
        mujoco.mj_resetData(model, data)
        mujoco.mj_forward(model, data)
        held = True
        for step in range(1, steps + 1):
            targets = grasp if step <= grasp_end else [0.0] * len(grasp)
            for a, t in zip(joint_acts, targets):
                data.ctrl[a] = t
            data.ctrl[base_act] = base_height(step, lift)
            t0 = time.perf_counter()
            mujoco.mj_step(model, data)
            dt = time.perf_counter() - t0
            touched = on_floor = False
            for c in data.contact[: data.ncon]:
                pair = {c.geom1, c.geom2}
                if obj in pair and pair & tips:
                    touched = True
                if obj in pair and model.geom("floor").id in pair:
                    on_floor = True
            if 551 <= step <= 650 and on_floor:
                held = False
            if episode > 0:
                total += dt
                n_steps += 1
                if touched:
                    contact += dt
                    n_contact += 1
        if episode > 0:
            held_all &= held
    us_episode = total * 1e6 / n_steps
    print(json.dumps({
        "us_per_step_contact": round(contact * 1e6 / n_contact, 2) if n_contact else 0.0,
        "us_per_step_episode": round(us_episode, 2),
        "steps_per_s_core": round(1e6 / us_episode),
        "contact_steps_per_episode": n_contact // args.episodes,
        "held": held_all,
        "mujoco": mujoco.__version__,
    }))


if __name__ == "__main__":
    main()
