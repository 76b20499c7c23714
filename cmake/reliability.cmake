# reliability tests (fault injection); owner: reliability part
