# A key with its associated value.
string key
string value
