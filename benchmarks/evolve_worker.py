"""bench_evolve's worker on a past commit (:mod:`benchmarks.baseline`): evaluates one
generation of ``avoid_obstacle`` chunk by chunk, as ``cambrain evolve`` did then.

Requests, one JSON line each: ``{"ask": "where"}`` -> the ``cambrain`` it imported;
``{"ask": "generation", "genomes": path, "seed": s, "chunk": c, "params": {...}}`` -> the
fitness values and the CPU-seconds they took. Uses only what that commit had:
``AvoidObstacle(**params).evaluate(genomes, seed, stream)``, stream i for chunk i.
"""

import json
import sys
import time

import numpy as np


def main() -> None:
    import cambrain
    from cambrain.plugins.codi.tasks import AvoidObstacle

    for line in sys.stdin:
        request = json.loads(line)
        if request["ask"] == "where":
            reply = {"cambrain": cambrain.__file__}
        else:
            task = AvoidObstacle(**request["params"])
            genomes, chunk = np.load(request["genomes"]), request["chunk"]
            t = time.process_time()
            fitness = np.concatenate([
                task.evaluate(genomes[i:i + chunk], request["seed"], i // chunk)
                for i in range(0, len(genomes), chunk)])
            reply = {"cpu": time.process_time() - t, "fitness": fitness.tolist()}
        print(json.dumps(reply), flush=True)


if __name__ == "__main__":
    main()
