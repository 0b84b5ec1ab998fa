// error[E0111]: 3:11
class A {
    state y: m = 0;
}
