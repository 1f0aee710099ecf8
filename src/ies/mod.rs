//! ANSI/IES LM-63 photometric files.
