"""glibc's allocator set to keep large blocks rather than hand them back to the kernel at once.

A contact cycle allocates and frees arrays of 0.1 to 12 MB all the time (per-frame element
arrays, a cycle's pressure and velocity stacks, messages). By default glibc serves each from a
fresh mmap and unmaps it on free, or trims the heap top, so the same pages are faulted in and
zeroed again and again: in knee-sim run that was about a third of a second of kernel time per
run in the node process, and more in the workers. Kept below 32 MB (the largest threshold glibc
accepts) and trimmed only past 256 MB, those blocks are reused. Elsewhere, or when the user has
set glibc's own MALLOC_*_ variables, nothing changes.
"""
import ctypes
import os
import sys

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3   # glibc's mallopt parameter numbers
MMAP_THRESHOLD_BYTES = 32 * 1024 * 1024
TRIM_THRESHOLD_BYTES = 256 * 1024 * 1024


def keep_large_blocks() -> bool:
    """True if the allocator took the settings (Linux with glibc), False if left as it was."""
    if not sys.platform.startswith('linux') or any(k.startswith('MALLOC_') for k in os.environ):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) and bool(mallopt(M_TRIM_THRESHOLD,
                                                                                  TRIM_THRESHOLD_BYTES))
