// warning[W0134]: 6:14
// error[E0129]: 9:22
class T { pole a: Pa; pole b: Pa; a = b; }
scheme S {
    t: T[3];
    for i in 3..1 {
        connect t[i].b = t[i + 1].a;
    }
    connect t[1].b = t[5].a;
}
