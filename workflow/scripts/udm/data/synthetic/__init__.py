"""The embedded synthetic RGB-D dataset (the pipeline's default ``synthetic``).

`generate.generate_synthetic(params, languages, seed, image_dir)` renders RGB and
depth PNGs of toy blocks, produce and (preset "large") everyday objects, and writes
simulated crowd descriptions in English, Spanish and Hindi whose noise (typos,
synonyms, wrong colours and names, annotator habits) is set by documented
parameters (`generate.default_params`)."""
