"""The iterative collection loop (trick 3) as a person at the console runs it: a client of
the console's API (:mod:`.client`), the simulated loop and its measurements
(:mod:`.simulate`), and the plot of a run (:mod:`.plot`)."""
