"""``relbeh lsp``: a language server for ``.rb`` files (pygls, stdio).

:mod:`.analysis` answers the editor's questions from the compiler alone (it imports
``relbeh_dsl`` only); :mod:`.server` speaks the protocol.
"""
