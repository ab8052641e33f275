"""FK of a chunked array over worker processes with Dask: the Robot pickles by its spec text,
so each worker evaluates its chunks on its own copy (python examples/python/dask_chunks.py;
needs `pip install "dask[array]"`, and says so without it)."""

import numpy as np

import poekin


def main():
    try:
        import dask.array as da
    except ImportError:
        print("dask is not installed: pip install 'dask[array]'")
        return
    psm = poekin.Robot.shipped("psm_classic")
    qs = da.random.uniform(-0.5, 0.5, size=(400_000, 6), chunks=(100_000, 6))
    qs = da.clip(qs, psm.lower, psm.upper)
    poses = qs.map_blocks(
        lambda block: psm.fk(block, threads=1),
        drop_axis=1,
        new_axis=[1, 2],
        chunks=(100_000, 4, 4),
        dtype=float,
    )
    result = poses.compute(scheduler="processes")
    some = np.asarray(qs[:5])
    assert np.array_equal(result[:5], psm.fk(some))
    print(f"{len(result)} poses from {qs.numblocks[0]} chunks in worker processes")


if __name__ == "__main__":
    main()
