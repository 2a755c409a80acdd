"""The machine description benchmarks print and fast paths are chosen from."""

from equivdp3.machine import FLAGS_OF_INTEREST, cpu_info, describe


def test_cpu_info_reads_this_machine():
    info = cpu_info()
    assert info["model"] and info["cpus"] >= 1
    assert set(info["flags"]) <= set(FLAGS_OF_INTEREST)
    assert info["model"] in describe()
