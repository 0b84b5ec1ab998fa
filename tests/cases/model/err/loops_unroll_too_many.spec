// error[E0129]: 7:9
class T { pole a: Pa; pole b: Pa; a = b; }
scheme S {
    t: T[2];
    connect t[1].b = t[2].a;
    for i in 1..10000 {
        for j in 1..2000 {
            for k in 1..2 { }
        }
    }
}
