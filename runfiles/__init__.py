"""The files a LIGGGHTS run writes, and how they are read and written: the layer that both decks
(which writes them) and postproc (which analyses them) stand on."""
