# Small programs that show the libraries' use.
