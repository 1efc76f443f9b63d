"""One module per workflow rule, named after the rule: `main(inputs=, outputs=,
params=, wildcards=, threads=)` reads the rule's input files, calls the domain
packages and writes its outputs. These are the only modules that read or write
the workflow's files; heavy imports (torch, gensim, cv2, matplotlib) happen
inside `main`, so light jobs start fast. One module is not a rule:
`classifier_tables`, the input tables the classifier-training stages share."""
