// Implemented in the foundation issue's io work.
