#!/usr/bin/python3
"""A synthetic formation_spy recording of N robots (benchmark input for
bench_page.sh): robots on a circle of radius r about a centre moving at
1 m/s, a tick and every robot's output at RATE Hz for DURATION s, one
rectangular obstacle, a mission. Usage: make_recording.py DIR N RATE DURATION"""
import json, math, os, sys

out, n, rate, duration = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
os.makedirs(out, exist_ok=True)
radius = 0.5 * n / math.pi  # about 3 m between neighbours
steps = int(duration * rate)
ns0 = 1_700_000_000_000_000_000


def line(t, sample):
    return json.dumps({"t_s": t, "source_timestamp_ns": ns0 + int(t * 1e9), "sample": sample})


with open(f"{out}/formation_obstacles.jsonl", "w") as f:
    f.write(line(0.0, {"obstacles": [{"id": 1, "shape": 0, "centre_x_m": radius, "centre_y_m": 0.0,
                                      "half_x_m": 3.0, "half_y_m": 3.0, "radius_m": 0.0,
                                      "influence_m": 3.0}]}) + "\n")
with open(f"{out}/formation_mission.jsonl", "w") as f:
    f.write(line(0.0, {"valid_from_step": 0, "alpha_m": radius, "k_sk": 100.0, "k_r": 1000.0,
                       "law_kind": 1, "force_x_N": 1.0, "force_y_N": 0.0, "amplitude_N": 0.0,
                       "length_m": 1.0, "waypoint_gain_Npm": 0.0, "max_force_N": 10.0,
                       "waypoint_tolerance_m": 0.2, "waypoints": [], "centre_x0_m": 0.0,
                       "centre_y0_m": 0.0}) + "\n")
with open(f"{out}/formation_world_tick.jsonl", "w") as ft, \
        open(f"{out}/formation_robot_output.jsonl", "w") as fo:
    for k in range(steps):
        t = 0.1 + k / rate
        sim = k / rate
        cx = sim
        poses = []
        for i in range(n):
            a = 2 * math.pi * i / n + 0.05 * sim
            poses.append({"robot_id": i, "active": True, "x_m": cx + radius * math.cos(a),
                          "y_m": radius * math.sin(a), "theta_rad": a + math.pi / 2, "v_mps": 1.0,
                          "omega_radps": 0.05})
        ft.write(line(t, {"step": k, "time_s": sim, "robots": poses, "relayed": []}) + "\n")
        for p in poses:
            fo.write(line(t + 0.001, {
                "robot_id": p["robot_id"], "step": k, "time_s": sim, "nav_x_m": p["x_m"] + 0.1,
                "nav_y_m": p["y_m"], "nav_vx_mps": 1.0, "nav_vy_mps": 0.0, "centre_x_m": cx,
                "centre_y_m": 0.0, "centre_vx_mps": 1.0, "centre_vy_mps": 0.0, "waypoint_index": -1,
                "zone_phase": 0, "mode": p["robot_id"] % 3, "ref_x_m": p["x_m"], "ref_y_m": p["y_m"],
                "ref_theta_rad": p["theta_rad"], "rho_e_m": 0.01, "phi_e_rad": 0.0,
                "theta_e_rad": 0.0, "tau_left_Nm": 0.0, "tau_right_Nm": 0.0, "inside_mask": 0,
                "batch_started": False}) + "\n")
topics = [("formation/world_tick", "formation_msgs::WorldTick", steps),
          ("formation/robot_output", "formation_msgs::RobotOutput", steps * n),
          ("formation/obstacles", "formation_msgs::ObstacleSet", 1),
          ("formation/mission", "formation_msgs::Mission", 1)]
json.dump({"format": "formation_spy recording", "version": 1, "domain": 0,
           "start_time_ns": ns0, "start_time": "synthetic", "duration_s": duration + 0.2,
           "complete": True, "stopped_by": "synthetic", "host": "", "recorder_pid": 0,
           "topics": [{"name": a, "type": b, "file": a.replace("/", "_") + ".jsonl", "samples": c,
                       "state_changes": 0} for a, b, c in topics]},
          open(f"{out}/recording.json", "w"), indent=2)
