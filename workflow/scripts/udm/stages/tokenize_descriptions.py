"""Rule tokenize_descriptions: one language's descriptions -> tokens and mention counts."""

from __future__ import annotations

import logging

from udm.core.artifacts import read_table, write_table
from udm.core.errors import InputError

log = logging.getLogger(__name__)


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.text.tokenize import keep_words_with, mention_counts, tokenize_descriptions, wordless_instances

    language = wildcards["lang"]
    options = params["tokenize"]
    descriptions = read_table(inputs["descriptions"], "descriptions")
    descriptions = descriptions[descriptions["language"] == language]
    if descriptions.empty:
        raise InputError(inputs["descriptions"], f"no descriptions in language '{language}'")
    tokens = tokenize_descriptions(
        descriptions, language, stem=options["stem"], keep_words=keep_words_with(options["extra_keep_words"])
    )
    n_empty = int((tokens["tokens"].map(len) == 0).sum())
    log.info("%s: %d descriptions, %d with no token left after stop words", language, len(tokens), n_empty)
    # such an instance is a negative of every word: say so (the count is in the artifact's metadata)
    wordless = wordless_instances(tokens)
    if wordless:
        shown = ", ".join(wordless[:10]) + (f", ... ({len(wordless) - 10} more)" if len(wordless) > 10 else "")
        log.warning(
            "%s: %d instance(s) whose descriptions hold only stop words or punctuation, so a negative for every "
            "word: %s",
            language,
            len(wordless),
            shown,
        )
    write_table(tokens, outputs["tokens"], "tokens", metadata={"wordless_instances": len(wordless)})
    write_table(mention_counts(tokens), outputs["mentions"], "mentions")
