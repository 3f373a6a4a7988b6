"""numpy (and scipy) references of the compiled kernels in src: the formulations each kernel
replaced, kept as the oracles their bit-for-bit tests compare against. Each kernel module's
docstring names its reference here. References import the package's constants, so a constant
changed in src changes kernel and reference alike.
"""
