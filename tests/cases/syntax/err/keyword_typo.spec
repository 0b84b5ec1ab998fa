// error[E0001]: 5:5
// A misspelt keyword is named as one, with the keyword meant: "unknown keyword `parm`; did
// you mean `param`?".
class C {
    parm m: kg;
    pole p;
}
