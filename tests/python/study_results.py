"""What the study tests compare: a result's document without its wall-clock figures, which
differ between any two runs (shared by test_study.py and test_study_cluster.py)."""
import json

WALL_CLOCK = (("run", "wall_s"), ("run", "frames_per_s"))


def doc(result):
    d = json.loads(json.dumps(result.to_dict(), default=lambda a: a.tolist()))
    for section, key in WALL_CLOCK:
        d.get(section, {}).pop(key, None)
    return d
