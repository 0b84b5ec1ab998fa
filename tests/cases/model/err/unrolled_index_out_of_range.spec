// error[E0129]: 7:27
// error[E0124]: 7:41
class T { pole p1: Pa; pole p2: Pa; p1 = p2; }
scheme S {
    t: T[3];
    for i in 1..3 {
        connect t[i].p2 = t[i + 1].p1 = t[4 - i].p2;
    }
}
