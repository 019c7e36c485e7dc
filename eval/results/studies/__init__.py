"""One module a campaign: its cells, its questions, its reference set, and its page (`build()`)."""
