#!/usr/bin/env python3
"""A posture servo over floatsim's lockstep protocol, with Python's standard library only.

Every control tick it commands q̇_j = clamp(kp · (q*_j − q_j), ±v_max), q*_j the middle of
joint j's range, from the joint encoders floatsim sends (the README's "Lockstep protocol").
examples/lockstep/posture.cpp is the same controller in C++; both give the same time series.

    floatsim run --controller-exec "python3 examples/lockstep/posture.py" --duration 2
"""
import json
import sys

KP = 2.0  # [1/s]


def main():
    stdin, stdout = sys.stdin.buffer, sys.stdout
    hello = json.loads(stdin.readline())
    target = [(lo + hi) * 0.5 for lo, hi in zip(hello["lower"], hello["upper"])]
    vmax = hello["max_joint_velocity"]
    stdout.write('{"images": false}\n')
    stdout.flush()
    for line in stdin:
        tick = json.loads(line)
        if tick["type"] != "tick":
            break
        if "image_bytes" in tick:  # only sent to a client that asked for images
            stdin.read(tick["image_bytes"])
        qdot = [max(-vmax, min(vmax, KP * (t - q))) for t, q in zip(target, tick["q"])]
        stdout.write(json.dumps({"qdot": qdot}) + "\n")
        stdout.flush()


if __name__ == "__main__":
    main()
