"""`charli lsp`: the language server (Language Server Protocol over stdio, on pygls).

    checker     diagnostics as you type: `charli check`'s, kept up to date edit by edit
    positions   character offsets and LSP positions (lines, UTF-16 columns)
    analysis    what a script's names are: definitions, uses, outline, hover, completion, tokens
    server      the pygls server wiring the two to the protocol

Only `server` imports pygls and lsprotocol (the `charli[lsp]` extra).
"""
