"""The CPU a cell's seconds name: its model name, family and model numbers, cores and vector units."""

import os

import pytest

from launch.sweeping.machine import cpu

ZEN1_VM = "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 23\nmodel\t\t: 1\nmodel name\t: AMD EPYC\n"
XEON = "processor\t: 0\ncpu family\t: 6\nmodel\t\t: 143\nmodel name\t: Intel(R) Xeon(R) Platinum 8481C CPU @ 2.70GHz\n"
ARM = "processor\t: 0\nBogoMIPS\t: 50.00\nCPU implementer\t: 0x41\n"


@pytest.mark.parametrize(
    "text, flags, expected",
    [
        # A VM's generic name: the numbers are what tell a Zen 1 EPYC from a later one.
        (ZEN1_VM, "fpu avx avx2 fma", "AMD EPYC (family 23, model 1), {n} cores, AVX2"),
        (
            XEON,
            "avx2 avx512f amx_bf16",
            "Intel(R) Xeon(R) Platinum 8481C CPU @ 2.70GHz (family 6, model 143), {n} cores, AMX/AVX-512/AVX2",
        ),
        (ARM, "fp asimd", "unknown CPU, {n} cores"),  # No model name, no numbers, no x86 vector unit.
    ],
)
def test_the_cpu_label_names_the_model_its_numbers_and_its_vector_units(tmp_path, text, flags, expected):
    path = tmp_path / "cpuinfo"
    # A second processor's block repeats the fields: the first one's are taken.
    path.write_text(f"{text}flags\t\t: {flags}\n\n{text.replace('23', '25')}flags\t\t: {flags}\n")
    assert cpu(str(path)) == expected.format(n=os.cpu_count())


def test_an_unreadable_cpuinfo_is_an_unknown_cpu(tmp_path):
    assert cpu(str(tmp_path / "absent")) == f"unknown CPU, {os.cpu_count()} cores"
