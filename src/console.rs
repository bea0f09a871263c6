//! Console output that never stops a run: with stdout or stderr closed (`armhil run | head -1`)
//! the text is lost, the run and its recording are not. (`println!` and `eprintln!` panic on
//! a closed pipe.)

/// Like `println!`, ignoring write errors.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// Like `eprintln!`, ignoring write errors.
#[macro_export]
macro_rules! note {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}
