# A directed 4-cycle: each agent listens to the next one (a_kl = 1 means agent k
# uses agent l's information). Exact threshold gamma* = sqrt(2)/2 = 0.7071; the
# paper's sufficient reading of zeta(mu) gives 1.414.
agents: [a, b, c, d]
edges: [[a, b, 1], [b, c, 1], [c, d, 1], [d, a, 1]]
