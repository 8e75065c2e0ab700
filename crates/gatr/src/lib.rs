//! placeholder: see the issue tracker
