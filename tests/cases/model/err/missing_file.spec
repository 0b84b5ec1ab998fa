// error[E0139]: 4:1
// A file loaded with `use "..."` that is not there: the path is relative to this file's folder.

use "no_such_scheme.spec";

scheme S {
    v: hydraulics.basic.Tank;
}
