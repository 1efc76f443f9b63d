"""Names in the result paths that jobs read (standard library only).

Apart from `udm.core.plan` and `udm.core.studies` on purpose: a stage that
imports a module reruns when that module changes (`udm.core.code_digest`), and
the VAE and final-model jobs need these two names, not the parse-time planning.
"""

# the infix of a study's variant run: <dataset>/variants/<key>_<value>
VARIANTS = "/variants/"
# the VAE subset label of the paper's protocol: every training-fold image
ALL_TRAINING = "all"
