"""The lowest layer of postproc: the paper's reported numbers, the binomial and the block bootstrap,
the avalanche tables read and written, and how numbers and a command's result print.  It imports no
other layer of postproc."""
